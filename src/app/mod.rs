//! The application layer: what the command line (and any other front end) does with the core and the
//! scenario layer. Each command is a library function that returns the text a user reads and writes its
//! files through [`io`] (atomically, all or nothing); the binary only parses arguments and prints.
//!
//! Inside this layer the modules point one way too:
//! [`io`], [`plot`] <- [`nominal`], [`chain`], [`studies`] (running and reducing) <- [`figures`] (drawing
//! their results) <- [`report`] (tables and verdicts) <- [`commands`] (one function per subcommand) and
//! [`reproduce`] (every figure and `validation/REPORT.md`).

pub mod chain;
pub mod commands;
pub mod figures;
pub mod io;
pub mod mission;
pub mod nominal;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod studies;

/// The error type of the application layer: every error of the layers below, with its message.
pub type AnyError = Box<dyn std::error::Error + Send + Sync>;
