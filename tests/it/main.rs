//! railmodes' integration tests, one binary (each test binary links the whole
//! crate with wgpu and faer; one keeps the build and the disk small). Each
//! module is one area, against something independent of the code under test:
//!
//! - [`calculix`]: CalculiX on the exported input deck.
//! - [`cli`]: the command line's one-line errors and exit codes.
//! - [`formats`]: `docs/formats.md` against the files written.
//! - [`mechanism`]: the paper's mechanism on the full model, secular against
//!   dense QR, mode-count convergence, Craig–Bampton against the direct solve.
//! - [`render`]: the renderer on lavapipe.
//! - [`second_solver`]: scipy/LAPACK on the exported matrices.
//! - [`study`]: sweeps, shards, merge, threshold.
//! - [`fuzz`]: seeded mutations of scenario files, arguments and JSON input.
//! - [`viewer`]: the viewer in egui's harness and in an Xvfb window.
mod calculix;
mod cli;
mod formats;
mod fuzz;
mod mechanism;
mod render;
mod second_solver;
mod study;
mod support;
mod viewer;
