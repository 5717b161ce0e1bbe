"""The command line: options, console output and every check of a flag or an output path."""
