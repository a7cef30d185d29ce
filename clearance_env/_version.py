"""The package version, in a leaf module so that modules of the package can name it without importing the package."""

__version__ = "0.2.0"
