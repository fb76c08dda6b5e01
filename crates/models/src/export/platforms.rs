//! The platforms an FMU carries a binary for, and where the exporter finds each binary.
//!
//! FMI 2.0 names one folder per platform under `binaries/`; this project builds three of them
//! (docs/platforms.md says how each is built and tested). Every binary is the same library,
//! packed as `binaries/<folder>/<modelIdentifier>.<extension>`.

use std::path::{Path, PathBuf};

/// An FMI 2.0 platform folder this project builds the FMU binary for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Platform {
    /// x86_64 Linux: `binaries/linux64/<id>.so`.
    Linux64,
    /// x86_64 Windows: `binaries/win64/<id>.dll`.
    Win64,
    /// macOS, one universal (x86_64 + arm64) binary: `binaries/darwin64/<id>.dylib`.
    Darwin64,
}

impl Platform {
    pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

    /// The folder under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The FMI 3.0 folders under `binaries/` (`<arch>-<os>`): the macOS binary is universal
    /// (x86_64 and arm64), so it goes into both macOS folders.
    pub fn folders3(self) -> &'static [&'static str] {
        match self {
            Platform::Linux64 => &["x86_64-linux"],
            Platform::Win64 => &["x86_64-windows"],
            Platform::Darwin64 => &["x86_64-darwin", "aarch64-darwin"],
        }
    }

    /// The extension of the binary inside the FMU.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
            Platform::Darwin64 => "dylib",
        }
    }

    /// The file name cargo gives this crate's cdylib on the platform.
    pub fn library_file(self) -> &'static str {
        match self {
            Platform::Linux64 => "libfsmc.so",
            Platform::Win64 => "fsmc.dll",
            Platform::Darwin64 => "libfsmc.dylib",
        }
    }

    /// A platform by its folder name.
    pub fn from_folder(name: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.folder() == name)
    }

    /// `linux64,win64,darwin64` or `all`: the platforms in the order of [`Platform::ALL`],
    /// each once.
    pub fn parse_list(list: &str) -> Result<Vec<Platform>, String> {
        let mut platforms = Vec::new();
        for name in list.split(',').map(str::trim) {
            if name == "all" {
                platforms.extend(Platform::ALL);
                continue;
            }
            let Some(p) = Platform::from_folder(name) else {
                let known: Vec<_> = Platform::ALL.iter().map(|p| p.folder()).collect();
                return Err(format!(
                    "unknown platform \"{name}\": expected {} or all (FMI 2.0 has no folder \
                     for other platforms; see docs/platforms.md)",
                    known.join(", ")
                ));
            };
            platforms.push(p);
        }
        platforms.sort();
        platforms.dedup();
        Ok(platforms)
    }

    /// Whether `bytes`, read from `path`, are a shared library for this platform: checked
    /// before packing, so that a binary in the wrong folder is an export error and not a
    /// host's load failure. linux64 also checks the exported FMI functions
    /// ([`super::check_library`]); win64 and darwin64 check the file's kind and architecture.
    pub fn check_binary(self, path: &Path, bytes: &[u8]) -> Result<(), String> {
        let header = match self {
            Platform::Linux64 => return super::check_library(path, bytes),
            Platform::Win64 => check_pe_x86_64(bytes),
            Platform::Darwin64 => check_mach_o(bytes),
        };
        header.map_err(|e| {
            format!(
                "the FMU binary {} is not a {} binary: {e}",
                path.display(),
                self.folder()
            )
        })
    }
}

/// The FMU binary for each platform an export packs.
#[derive(Clone, Debug, PartialEq)]
pub struct Binaries(Vec<(Platform, PathBuf)>);

impl Binaries {
    /// One linux64 binary (the default export: this machine's `cargo build --release`).
    pub fn linux64(library: &Path) -> Binaries {
        Binaries(vec![(Platform::Linux64, library.to_path_buf())])
    }

    /// `<dir>/<folder>/<library file>` for each platform, e.g. `<dir>/win64/fsmc.dll`, the
    /// layout the cross build writes. Every requested binary must be there.
    pub fn from_dir(dir: &Path, platforms: &[Platform]) -> Result<Binaries, String> {
        if platforms.is_empty() {
            return Err("no platform requested".into());
        }
        let mut found = Vec::new();
        let mut missing = Vec::new();
        for &p in platforms {
            let path = dir.join(p.folder()).join(p.library_file());
            if path.is_file() {
                found.push((p, path));
            } else {
                missing.push(format!("{} ({})", p.folder(), path.display()));
            }
        }
        if !missing.is_empty() {
            return Err(format!(
                "no FMU binary for {}: build the cross binaries with `bash tests/cross/build.sh` \
                 (toolchains: `bash tests/cross/setup.sh`, see docs/platforms.md) or name their \
                 directory with --library-dir",
                missing.join(", ")
            ));
        }
        Ok(Binaries(found))
    }

    pub fn platforms(&self) -> Vec<Platform> {
        self.0.iter().map(|(p, _)| *p).collect()
    }

    pub fn iter(&self) -> impl Iterator<Item = (Platform, &Path)> {
        self.0.iter().map(|(p, path)| (*p, path.as_path()))
    }
}

fn u16_le(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_le(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u32_be(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// PE, x86-64 (AMD64), a DLL.
fn check_pe_x86_64(b: &[u8]) -> Result<(), String> {
    if b.get(..2) != Some(b"MZ") {
        return Err("not a PE file (a win64 binary is a DLL)".into());
    }
    const AMD64: u16 = 0x8664;
    const IMAGE_FILE_DLL: u16 = 0x2000;
    let pe = u32_le(b, 0x3c).ok_or("a truncated DOS header")? as usize;
    if b.get(pe..pe + 4) != Some(b"PE\0\0") {
        return Err("no PE signature after the DOS header".into());
    }
    let machine = u16_le(b, pe + 4).ok_or("a truncated PE header")?;
    let characteristics = u16_le(b, pe + 22).ok_or("a truncated PE header")?;
    if machine != AMD64 {
        return Err(format!(
            "a PE file for machine {machine:#06x}, not x86-64 ({AMD64:#06x})"
        ));
    }
    if characteristics & IMAGE_FILE_DLL == 0 {
        return Err("a PE executable, not a DLL".into());
    }
    Ok(())
}

const CPU_TYPE_X86_64: u32 = 0x0100_0007;
const CPU_TYPE_ARM64: u32 = 0x0100_000c;

/// A Mach-O dylib for x86_64 (thin, or universal with x86_64 among its architectures).
fn check_mach_o(b: &[u8]) -> Result<(), String> {
    const FAT_MAGIC: u32 = 0xcafe_babe;
    const MH_MAGIC_64: u32 = 0xfeed_facf;
    const MH_DYLIB: u32 = 6;
    let cpu_name = |cpu: u32| match cpu {
        CPU_TYPE_X86_64 => "x86_64".to_string(),
        CPU_TYPE_ARM64 => "arm64".to_string(),
        other => format!("cpu type {other:#x}"),
    };
    let thin = |at: usize| -> Result<u32, String> {
        if b.len() < at.saturating_add(16) {
            return Err("a truncated Mach-O image".into());
        }
        if u32_le(b, at) != Some(MH_MAGIC_64) {
            return Err("not a 64-bit Mach-O image".into());
        }
        let cpu = u32_le(b, at + 4).unwrap_or_default();
        let filetype = u32_le(b, at + 12).unwrap_or_default();
        if filetype != MH_DYLIB {
            return Err(format!(
                "a Mach-O file of type {filetype}, not a dylib ({MH_DYLIB})"
            ));
        }
        Ok(cpu)
    };
    let cpus = if u32_be(b, 0) == Some(FAT_MAGIC) {
        let n = u32_be(b, 4).ok_or("a truncated universal header")?;
        if n == 0 || n > 16 {
            return Err(format!("a universal binary with {n} architectures"));
        }
        let mut cpus = Vec::new();
        for i in 0..n as usize {
            let entry = 8 + 20 * i;
            let offset = u32_be(b, entry + 8).ok_or("a truncated universal header")?;
            cpus.push(thin(offset as usize)?);
        }
        cpus
    } else {
        vec![thin(0)?]
    };
    if !cpus.contains(&CPU_TYPE_X86_64) {
        let names: Vec<_> = cpus.into_iter().map(cpu_name).collect();
        return Err(format!(
            "a Mach-O dylib for {} without x86_64: FMI 2.0's darwin64 must load on Intel Macs",
            names.join(" + ")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_in_a_fixed_order() {
        use Platform::*;
        assert_eq!(
            Platform::parse_list("all").unwrap(),
            [Linux64, Win64, Darwin64]
        );
        assert_eq!(
            Platform::parse_list("darwin64, linux64,darwin64").unwrap(),
            [Linux64, Darwin64]
        );
        let e = Platform::parse_list("linux64,aarch64-linux").unwrap_err();
        assert!(
            e.contains("\"aarch64-linux\"") && e.contains("linux64, win64, darwin64"),
            "{e}"
        );
        assert!(Platform::parse_list("").is_err());
    }

    #[test]
    fn missing_binaries_are_named() {
        let dir = std::env::temp_dir().join(format!("fsmc-binaries-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("win64")).unwrap();
        std::fs::write(dir.join("win64/fsmc.dll"), b"MZ").unwrap();
        let ok = Binaries::from_dir(&dir, &[Platform::Win64]).unwrap();
        assert_eq!(ok.platforms(), [Platform::Win64]);
        let e = Binaries::from_dir(&dir, &Platform::ALL).unwrap_err();
        assert!(e.contains("linux64 (") && e.contains("darwin64 ("), "{e}");
        assert!(!e.contains("fsmc.dll"), "{e}");
        assert!(
            e.contains("libfsmc.dylib") && e.contains("tests/cross/build.sh"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn pe(machine: u16, characteristics: u16) -> Vec<u8> {
        let mut b = vec![0u8; 0x80 + 24];
        b[..2].copy_from_slice(b"MZ");
        b[0x3c..0x40].copy_from_slice(&0x80u32.to_le_bytes());
        b[0x80..0x84].copy_from_slice(b"PE\0\0");
        b[0x84..0x86].copy_from_slice(&machine.to_le_bytes());
        b[0x96..0x98].copy_from_slice(&characteristics.to_le_bytes());
        b
    }

    fn mach_o(cpu: u32, filetype: u32) -> Vec<u8> {
        let mut b = vec![0u8; 32];
        b[..4].copy_from_slice(&0xfeed_facfu32.to_le_bytes());
        b[4..8].copy_from_slice(&cpu.to_le_bytes());
        b[12..16].copy_from_slice(&filetype.to_le_bytes());
        b
    }

    fn fat(slices: &[Vec<u8>]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(0xcafe_babeu32.to_be_bytes());
        b.extend((slices.len() as u32).to_be_bytes());
        let mut offset = 8 + 20 * slices.len();
        for s in slices {
            b.extend(u32_le(s, 4).unwrap().to_be_bytes());
            b.extend(0u32.to_be_bytes());
            b.extend((offset as u32).to_be_bytes());
            b.extend((s.len() as u32).to_be_bytes());
            b.extend(0u32.to_be_bytes());
            offset += s.len();
        }
        for s in slices {
            b.extend(s);
        }
        b
    }

    #[test]
    fn each_folder_takes_only_its_own_kind_of_binary() {
        let path = Path::new("lib");
        let so = b"\x7fELF\x02\x01\x01\0\0\0\0\0\0\0\0\0\x03\0\x3e\0".to_vec();
        let dll = pe(0x8664, 0x2022);
        let universal = fat(&[mach_o(CPU_TYPE_X86_64, 6), mach_o(CPU_TYPE_ARM64, 6)]);
        Platform::Win64.check_binary(path, &dll).unwrap();
        Platform::Darwin64.check_binary(path, &universal).unwrap();
        Platform::Darwin64
            .check_binary(path, &mach_o(CPU_TYPE_X86_64, 6))
            .unwrap();
        for (p, bytes, why) in [
            // linux64 is check_library's (tests/export_checks.rs has its cases).
            (Platform::Linux64, dll.clone(), "binaries/linux64 needs"),
            (Platform::Win64, so.clone(), "not a PE"),
            (Platform::Win64, pe(0xaa64, 0x2022), "0xaa64"),
            (Platform::Win64, pe(0x8664, 0x0022), "not a DLL"),
            (Platform::Darwin64, so.clone(), "not a 64-bit Mach-O"),
            (Platform::Darwin64, vec![0xcf, 0xfa], "truncated"),
            (
                Platform::Darwin64,
                mach_o(CPU_TYPE_ARM64, 6),
                "arm64 without x86_64",
            ),
            (
                Platform::Darwin64,
                mach_o(CPU_TYPE_X86_64, 2),
                "not a dylib",
            ),
            (Platform::Darwin64, universal[..30].to_vec(), "truncated"),
        ] {
            let e = p.check_binary(path, &bytes).unwrap_err();
            assert!(e.contains(why), "{p:?}: {e}");
        }
    }
}
