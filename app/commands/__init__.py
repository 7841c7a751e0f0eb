"""Sub-commands of `glovelab`: each module defines ``register(subparsers)``."""
