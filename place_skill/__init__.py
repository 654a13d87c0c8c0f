"""place-by-touch skill plugin: phase behaviours, blackboard schema, Robot protocol, CLI."""
