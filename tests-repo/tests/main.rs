//! The tests of the repository that need files the published `fixel` crate does not ship, one
//! test crate (run one part with a name filter, e.g. `cargo test -p fixel-tests-repo firmware`):
//!
//! - `firmware`: the firmware images (`firmware/`) under QEMU against the host, byte for byte
//!   (built and run by `qemu`), and the image of a scene exported by the simulator against the
//!   simulator's committed PNG of it.
//! - `baked`: the baked assets committed in `firmware/common/src/baked` are what baking
//!   produces now, and their values round-trip.

mod baked;
mod firmware;
mod qemu;
