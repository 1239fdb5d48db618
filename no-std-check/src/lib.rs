//! Proves that the QP kernel builds and solves without std.
#![no_std]
