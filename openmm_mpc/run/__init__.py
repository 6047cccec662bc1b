"""The run workflow the command line calls: outputs, checkpoint and resume, the stability guard, the summary."""
