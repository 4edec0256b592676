"""The `robotlib` sub-commands, one module each.

Every module here defines ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` on it. `robotlib.cli` discovers them, so a new command is a new file; the
package `shared` holds what several commands share. Keep these modules thin: argument parsing
and printing only, the work lives in the library.
"""
