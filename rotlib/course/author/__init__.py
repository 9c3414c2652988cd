"""Author: the instructor source format (roles, solution regions) and its validation."""
