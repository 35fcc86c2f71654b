from grasptool.cli import main

main()
