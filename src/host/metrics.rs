//! Image error metrics against a reference: coverage mismatches, colour error, PSNR.
