//! Cross-crate checks of the workspace (tests in `tests/`) and what the tick bench and the
//! `tick_loop` example share: the tick sequences they time, on every committed solver.

pub mod tick_sequences;
