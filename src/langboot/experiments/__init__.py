"""The application layer: pipelines that cross domain packages."""
