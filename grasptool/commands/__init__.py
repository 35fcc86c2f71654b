"""One module per subcommand; each exposes a click command wired by grasptool.cli."""
