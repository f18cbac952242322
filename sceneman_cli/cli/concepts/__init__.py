"""`sceneman concepts ...`: spatial concepts, one module per subcommand on a sub-app."""

from sceneman_cli.cli.concepts import (  # noqa: F401  (importing a module registers its command)
    evaluate,
    fit,
    import_emlab,
    import_spco,
    name,
    plot,
    simulate,
    split,
    what,
    where,
)
