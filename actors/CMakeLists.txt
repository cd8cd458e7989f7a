# actors: filled in by its module's work; empty until then.
