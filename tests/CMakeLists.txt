# Cross-library and command-line tests.
