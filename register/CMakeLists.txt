# The register stage library lands with its issue.
