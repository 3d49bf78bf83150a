"""The foundation every layer stands on: errors, unit conversions, files and child processes.

Nothing here imports another layer of mmagents (the bundled robots' folder aside).
"""
