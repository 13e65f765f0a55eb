"""The editing engine: stateful but headless (document, commands, workers). Built on como_core."""
