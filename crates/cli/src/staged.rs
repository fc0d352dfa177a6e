//! A command's files and its standard streams: every output is claimed before any work (not an
//! input, not twice, its folder there and writable), written to a temporary sibling, and put in
//! place with the others only when the whole command succeeded (core's `Outputs`). `-` is
//! standard output for text outputs. Printing never panics: a closed pipe ends the program
//! quietly, as Unix tools do, and any other write error is a one-line error.

use std::io::Write;
use std::path::Path;

use anyhow::{Result, anyhow};
use morphoseg_io::{Inputs, Outputs, mesh_output_paths};

/// The outputs of one command.
pub struct Staged {
    outputs: Outputs,
}

impl Staged {
    /// Outputs of a command reading `inputs` (which no output may be).
    pub fn new(inputs: &[&Path]) -> Self {
        Self {
            outputs: Outputs::new(inputs),
        }
    }

    /// Outputs of one mesh of a command over many, whose inputs were looked up once.
    pub fn of_inputs(inputs: std::sync::Arc<Inputs>) -> Self {
        Self {
            outputs: Outputs::of_inputs(inputs),
        }
    }

    /// Reserves the command's work folder, which no output may be (call before the claims).
    pub fn work_folder(&mut self, folder: Option<&Path>) {
        if let Some(folder) = folder {
            self.outputs.reserve_folder(folder);
        }
    }

    /// Claims a binary output (a file, a device or a FIFO, not `-`).
    pub fn file(&mut self, path: Option<&Path>) -> Result<()> {
        if let Some(path) = path {
            self.outputs.claim(path, false)?;
        }
        Ok(())
    }

    /// Claims a text output, where `-` means standard output.
    pub fn text(&mut self, path: Option<&Path>) -> Result<()> {
        if let Some(path) = path {
            self.outputs.claim(path, true)?;
        }
        Ok(())
    }

    /// Claims a mesh output and, for a labelled OBJ, its material file.
    pub fn mesh(&mut self, path: Option<&Path>, labelled: bool) -> Result<()> {
        if let Some(path) = path {
            for p in mesh_output_paths(path, labelled) {
                self.outputs.claim(&p, false)?;
            }
        }
        Ok(())
    }

    /// Core's staging, for its writers (`write_mesh_to`, `write_seg_to`).
    pub fn outputs(&mut self) -> &mut Outputs {
        &mut self.outputs
    }

    /// Stages the content of a claimed output.
    pub fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        self.outputs.write(path, write)?;
        Ok(())
    }

    /// Stages bytes for a claimed output.
    pub fn bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        self.write(path, |w| w.write_all(bytes))
    }

    /// Stages one line of text (a JSON report) for a claimed output.
    pub fn line(&mut self, path: &Path, text: &str) -> Result<()> {
        self.write(path, |w| writeln!(w, "{text}"))
    }

    /// Puts every output in place, then prints what went to standard output.
    pub fn finish(self) -> Result<()> {
        let stdout = self.outputs.commit()?;
        if stdout.is_empty() {
            Ok(())
        } else {
            print_bytes(&stdout)
        }
    }
}

/// Writes to standard output; a closed pipe ends the program with success and no message.
pub fn print_bytes(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(anyhow!("cannot write to standard output: {e}")),
    }
}

/// [`print_bytes`] of formatted text.
pub fn print_fmt(args: std::fmt::Arguments<'_>) -> Result<()> {
    print_bytes(std::fmt::format(args).as_bytes())
}

/// Writes a line to standard error, ignoring failure: there is nowhere left to report it.
pub fn eprint_line(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// `println!` that returns an error instead of panicking (see [`print_bytes`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::staged::print_bytes(b"\n") };
    ($($arg:tt)*) => {
        $crate::staged::print_fmt(format_args!("{}\n", format_args!($($arg)*)))
    };
}
