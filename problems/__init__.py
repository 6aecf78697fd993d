"""Task files: schema, safe expressions, building models from YAML; the bundled tasks."""
