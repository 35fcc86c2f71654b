"""Reports: pictures, thesis tables side by side with ours, plots."""
