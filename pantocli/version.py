"""The package's version: a leaf, so that every layer can stamp its outputs without importing the
package's face (:mod:`pantocli`)."""

__version__ = "0.1.0"
