//! Cube maps: six square faces sampled by a direction (reflection, sky).
