"""Relation models: the relations' reference frames and cylindrical distributions, fitting them, and the
tasks that make sense in a scene (the relations themselves are declared in
:mod:`sceneman_cli.relation_catalog`)."""
