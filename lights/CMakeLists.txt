# The lights stage library lands with its issue.
