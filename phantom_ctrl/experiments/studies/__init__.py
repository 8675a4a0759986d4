"""Studies beyond the paper: a human push, sensing, generalisation, collisions, real-robot logs."""
