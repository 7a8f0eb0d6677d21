//! The little semihosting the harness needs beyond `hprintln!`: create and write a host file,
//! and fixed-capacity text buffers (no allocator).

use core::fmt::{self, Write};

use cortex_m_semihosting::{nr, syscall};

/// A semihosting call failed (the host refused the file or the write).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct HostIoError;

/// A host file opened for writing through semihosting.
pub struct HostFile {
    fd: usize,
}

impl HostFile {
    /// Creates (truncates) `path`, relative to QEMU's working directory.
    pub fn create(path: &PathBuf) -> Result<Self, HostIoError> {
        let bytes = path.as_nul_terminated();
        // SAFETY: the argument block is valid for the call; the name is NUL-terminated and its
        // length excludes the NUL, as SYS_OPEN requires.
        let fd = unsafe {
            syscall(
                nr::OPEN,
                &[
                    bytes.as_ptr() as usize,
                    nr::open::W_TRUNC_BINARY,
                    bytes.len() - 1,
                ],
            )
        };
        if fd as isize == -1 {
            Err(HostIoError)
        } else {
            Ok(HostFile { fd })
        }
    }

    /// Writes all of `buf`.
    pub fn write_all(&self, mut buf: &[u8]) -> Result<(), HostIoError> {
        while !buf.is_empty() {
            // SAFETY: `buf` is valid for reads of `buf.len()` bytes during the call.
            // SYS_WRITE returns the number of bytes NOT written.
            let left = unsafe { syscall(nr::WRITE, &[self.fd, buf.as_ptr() as usize, buf.len()]) };
            if left > buf.len() {
                return Err(HostIoError);
            }
            if left == buf.len() {
                return Err(HostIoError); // no progress
            }
            buf = &buf[buf.len() - left..];
        }
        Ok(())
    }

    /// Moves the write position to byte `pos` from the start of the file (past its end, the
    /// gap reads as zeros).
    pub fn seek(&self, pos: usize) -> Result<(), HostIoError> {
        // SAFETY: the argument block is valid for the call. SYS_SEEK returns 0 on success.
        let status = unsafe { syscall(nr::SEEK, &[self.fd, pos]) };
        if status == 0 {
            Ok(())
        } else {
            Err(HostIoError)
        }
    }
}

impl Drop for HostFile {
    fn drop(&mut self) {
        // SAFETY: closes a descriptor this value owns.
        unsafe {
            syscall(nr::CLOSE, &[self.fd]);
        }
    }
}

/// A text buffer of fixed capacity; text past the capacity is dropped.
pub struct Text<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> Text<N> {
    /// An empty buffer.
    pub const fn new() -> Self {
        Text {
            buf: [0; N],
            len: 0,
        }
    }

    /// Appends formatted text (truncated at the capacity).
    pub fn push_fmt(&mut self, args: fmt::Arguments) {
        let _ = self.write_fmt(args);
    }

    /// Appends `num / den` with one decimal (`n/a` when `den` is 0).
    pub fn push_tenths(&mut self, num: u64, den: u64) {
        match (num * 10 + den / 2).checked_div(den) {
            Some(t) => self.push_fmt(format_args!("{}.{}", t / 10, t % 10)),
            None => self.push_fmt(format_args!("n/a")),
        }
    }

    /// The text so far.
    pub fn as_str(&self) -> &str {
        // Only whole `str`s are ever copied in (see `write_str`).
        core::str::from_utf8(&self.buf[..self.len]).unwrap_or("<invalid>")
    }
}

impl<const N: usize> Default for Text<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Write for Text<N> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = N - self.len;
        if s.len() > room {
            return Err(fmt::Error);
        }
        self.buf[self.len..self.len + s.len()].copy_from_slice(s.as_bytes());
        self.len += s.len();
        Ok(())
    }
}

/// One report line.
pub type Line = Text<200>;

/// A NUL-terminated host path.
pub struct PathBuf(Text<48>);

impl PathBuf {
    /// `target/fw-out/<board>-<variant>-<frame:04>.raw`.
    pub fn frame(board: &str, variant: &str, frame: u32) -> Self {
        let mut t = Text::new();
        t.push_fmt(format_args!(
            "target/fw-out/{}-{}-{:04}.raw\0",
            board, variant, frame
        ));
        PathBuf(t)
    }

    fn as_nul_terminated(&self) -> &[u8] {
        let b = self.0.as_str().as_bytes();
        if b.last() == Some(&0) {
            b
        } else {
            b"\0" // truncated: opening "" fails and is reported
        }
    }

    /// The path without its NUL.
    pub fn as_str(&self) -> &str {
        self.0.as_str().trim_end_matches('\0')
    }
}
