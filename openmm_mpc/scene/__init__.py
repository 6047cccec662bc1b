"""The scene: the declarative, validated description of a coupled run, and its TOML form."""
