//! The names of the binary folders: FMI 2.0's `linux64`, `win64`, `darwin64`; FMI 3.0's
//! `<arch>-<os>` (`x86_64-linux`, `aarch64-darwin` ...).

use crate::FmiVersion;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Os {
    Linux,
    Windows,
    Darwin,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arch {
    X86_64,
    Aarch64,
}

impl Os {
    /// The extension of a shared library on the system.
    pub fn library_extension(self) -> &'static str {
        match self {
            Os::Linux => "so",
            Os::Windows => "dll",
            Os::Darwin => "dylib",
        }
    }
}

/// The folder under `binaries/` for `arch`/`os` in `version`, or `None` where FMI 2.0 has no
/// name for it (2.0 names only 32/64-bit x86 systems; a macOS binary for both architectures
/// goes to `darwin64`).
pub fn binary_folder(version: FmiVersion, arch: Arch, os: Os) -> Option<&'static str> {
    match version {
        FmiVersion::V2 => match (arch, os) {
            (Arch::X86_64, Os::Linux) => Some("linux64"),
            (Arch::X86_64, Os::Windows) => Some("win64"),
            (_, Os::Darwin) => Some("darwin64"),
            (Arch::Aarch64, _) => None,
        },
        FmiVersion::V3 => Some(match (arch, os) {
            (Arch::X86_64, Os::Linux) => "x86_64-linux",
            (Arch::X86_64, Os::Windows) => "x86_64-windows",
            (Arch::X86_64, Os::Darwin) => "x86_64-darwin",
            (Arch::Aarch64, Os::Linux) => "aarch64-linux",
            (Arch::Aarch64, Os::Windows) => "aarch64-windows",
            (Arch::Aarch64, Os::Darwin) => "aarch64-darwin",
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders() {
        assert_eq!(
            binary_folder(FmiVersion::V2, Arch::X86_64, Os::Linux),
            Some("linux64")
        );
        assert_eq!(
            binary_folder(FmiVersion::V3, Arch::X86_64, Os::Linux),
            Some("x86_64-linux")
        );
        assert_eq!(
            binary_folder(FmiVersion::V3, Arch::Aarch64, Os::Darwin),
            Some("aarch64-darwin")
        );
        assert_eq!(
            binary_folder(FmiVersion::V2, Arch::Aarch64, Os::Linux),
            None
        );
    }
}
