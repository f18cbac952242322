from sceneman_cli.cli import main

main()
