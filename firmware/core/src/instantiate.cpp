// Explicit instantiations of the core templates for the board (float) and the host (double).
