"""Sub-commands of the `cohand` command line; each module has `register(subparsers)`."""
