# The package's version: the project's (CMakeLists.txt), which tests/clients/python/test_install.py
# checks, kept here so that a copy of clients/python alone installs.
VERSION = "0.16.0"
