//! The command line's standard output. A reader that stops reading (`fsmc export | head -1`)
//! ends the process as it ends a C tool: by SIGPIPE, quietly (status 141 in a shell), after
//! removing the master's extraction directories, instead of `println!`'s panic ("failed
//! printing to stdout: Broken pipe"). Rust ignores SIGPIPE, so the closed pipe arrives here as
//! the error EPIPE of a write.

use std::io::Write;

/// `println!` to standard output that ends the process quietly on a closed pipe.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::output::write_out(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::output::write_out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` to standard output that ends the process quietly on a closed pipe.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::write_out(format_args!($($arg)*))
    };
}

/// `eprintln!` that ignores a closed or failing stderr (see `fsmc_master::write_stderr`)
/// instead of panicking: the exit status still tells the failure.
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::master::write_stderr(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// Writes `text` to standard output; see the module's text for a closed pipe. Any other
/// failure to write is an error message and exit status 1.
pub fn write_out(text: std::fmt::Arguments) {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_fmt(text).and_then(|()| stdout.flush()) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => closed_pipe(),
        Err(e) => {
            errln!("error: cannot write to standard output: {e}");
            std::process::exit(1)
        }
    }
}

/// Ends the process as SIGPIPE's default action does (the reader is gone: nothing is wrong).
fn closed_pipe() -> ! {
    fsmc_master::remove_live_extraction_dirs();
    let _ = signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGPIPE);
    // Not reached where the signal's default action can be restored.
    std::process::exit(141)
}
