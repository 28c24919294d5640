"""Storage: models, engine and session factories, signal codec, migrations runner."""
