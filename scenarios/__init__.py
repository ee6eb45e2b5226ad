"""The scenario catalogue's YAML files, installed as the package data ``drake_hri.catalog``."""
