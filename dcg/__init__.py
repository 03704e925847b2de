"""Distributed Correspondence Graph: world model, symbols, phrase trees, factor model, inference."""

__version__ = "0.1.0"
