//! The platforms an FMU carries a binary for, and where the exporter finds each binary.
//!
//! FMI 2.0 names one folder per platform under `binaries/` (x86 systems only); FMI 3.0 names
//! `<arch>-<os>` folders. This project builds four binaries (docs/platforms.md says how each is
//! built and tested): three for both versions, aarch64 Linux for FMI 3.0 only. Every binary is
//! the same library, packed as `binaries/<folder>/<modelIdentifier>.<extension>`.

use fsmc_fmi_slave::FmiVersion;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A platform this project builds the FMU binary for, by its name on `--platforms` and in the
/// cross build's tree ([`Platform::folder`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Platform {
    /// x86_64 Linux: `binaries/linux64/<id>.so`.
    Linux64,
    /// x86_64 Windows: `binaries/win64/<id>.dll`.
    Win64,
    /// macOS, one universal (x86_64 + arm64) binary: `binaries/darwin64/<id>.dylib`.
    Darwin64,
    /// aarch64 Linux: FMI 3.0's `binaries/aarch64-linux/<id>.so`; FMI 2.0 has no folder for it.
    Aarch64Linux,
}

impl Platform {
    pub const ALL: [Platform; 4] = [
        Platform::Linux64,
        Platform::Win64,
        Platform::Darwin64,
        Platform::Aarch64Linux,
    ];

    /// Its name on `--platforms` and its folder in the cross build's tree: the FMI 2.0 folder
    /// where FMI 2.0 has one ([`Platform::fmi2_folder`]), else the FMI 3.0 one.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
            Platform::Aarch64Linux => "aarch64-linux",
        }
    }

    /// The FMI 2.0 folder under `binaries/`, or `None` where FMI 2.0 names none (it names
    /// x86 systems only; hosts that map aarch64 Linux to `linux64` would load an x86-64 file).
    pub fn fmi2_folder(self) -> Option<&'static str> {
        match self {
            Platform::Aarch64Linux => None,
            p => Some(p.folder()),
        }
    }

    /// The FMI 3.0 folders under `binaries/` (`<arch>-<os>`): the macOS binary is universal
    /// (x86_64 and arm64), so it goes into both macOS folders.
    pub fn folders3(self) -> &'static [&'static str] {
        match self {
            Platform::Linux64 => &["x86_64-linux"],
            Platform::Win64 => &["x86_64-windows"],
            Platform::Darwin64 => &["x86_64-darwin", "aarch64-darwin"],
            Platform::Aarch64Linux => &["aarch64-linux"],
        }
    }

    /// The extension of the binary inside the FMU.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => "so",
            Platform::Win64 => "dll",
            Platform::Darwin64 => "dylib",
        }
    }

    /// The file name cargo gives this crate's cdylib on the platform.
    pub fn library_file(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => "libfsmc.so",
            Platform::Win64 => "fsmc.dll",
            Platform::Darwin64 => "libfsmc.dylib",
        }
    }

    /// A platform by its folder name.
    pub fn from_folder(name: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.folder() == name)
    }

    /// `linux64,win64,darwin64,aarch64-linux` or `all`: the platforms in the order of
    /// [`Platform::ALL`], each once.
    pub fn parse_list(list: &str) -> Result<Vec<Platform>, String> {
        Requested::parse(list).map(|r| r.platforms)
    }

    /// Whether `bytes`, read from `path`, are a shared library for this platform: checked
    /// before packing, so that a binary in the wrong folder is an export error and not a
    /// host's load failure. linux64 also checks the exported FMI functions
    /// ([`super::check_library`]); win64 and darwin64 check the file's kind and architecture.
    pub fn check_binary(self, path: &Path, bytes: &[u8]) -> Result<(), String> {
        let header = match self {
            Platform::Linux64 => return super::check_library(path, bytes),
            Platform::Aarch64Linux => {
                return super::check_elf_library(
                    path,
                    bytes,
                    object::Architecture::Aarch64,
                    "binaries/aarch64-linux needs a 64-bit AArch64 ELF shared object exporting the FMI functions (the aarch64-linux/libfsmc.so of tests/cross/build.sh)",
                );
            }
            Platform::Win64 => check_pe_x86_64(bytes),
            Platform::Darwin64 => check_mach_o(bytes),
        };
        header.map_err(|e| {
            format!(
                "the FMU binary {} is not a {} binary: {e}",
                path.display(),
                self.folder()
            )
        })?;
        check_exports(path, bytes, FmiVersion::V2)
    }
}

/// The functions a binary must export to be loaded by the hosts of FMI `version`.
pub fn required_functions(version: FmiVersion) -> &'static [&'static str] {
    match version {
        FmiVersion::V2 => &super::FMI2_CS_FUNCTIONS,
        FmiVersion::V3 => &fsmc_fmi_slave::ffi3::FMI3_FUNCTIONS,
    }
}

/// Refuses a binary (ELF, PE or Mach-O, thin or universal) that does not export every function
/// of [`required_functions`]: a host binds them all when it loads the library.
pub fn check_exports(path: &Path, bytes: &[u8], version: FmiVersion) -> Result<(), String> {
    let exported =
        exported_functions(bytes).map_err(|e| format!("the FMU binary {}: {e}", path.display()))?;
    let required = required_functions(version);
    let missing: Vec<&str> = required
        .iter()
        .copied()
        .filter(|f| !exported.contains(*f))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let what = match version {
        FmiVersion::V2 => "FMI 2.0 Co-Simulation functions",
        FmiVersion::V3 => "FMI 3.0 functions",
    };
    Err(format!(
        "the FMU binary {} does not export {} of the {} {what} ({}): an FMI {} FMU needs the \
         library of `cargo build --release` (crates/fmu) for its platform",
        path.display(),
        missing.len(),
        required.len(),
        missing.join(", "),
        version.as_str()
    ))
}

/// The names of the functions a shared library exports: an ELF file's dynamic symbols, a PE
/// file's export table, a Mach-O image's exports without the `_` the C compiler puts in front;
/// of a universal Mach-O binary, those that every architecture exports.
pub fn exported_functions(bytes: &[u8]) -> Result<BTreeSet<String>, String> {
    use object::read::macho::{FatArch, MachOFatFile32};
    use object::{BinaryFormat, Object, ObjectSymbol};
    if u32_be(bytes, 0) == Some(0xcafe_babe) {
        let fat = MachOFatFile32::parse(bytes)
            .map_err(|e| format!("not a readable universal binary ({e})"))?;
        let mut common: Option<BTreeSet<String>> = None;
        for arch in fat.arches() {
            let slice = arch
                .data(bytes)
                .map_err(|e| format!("a universal binary with a truncated slice ({e})"))?;
            let names = exported_functions(slice)?;
            common = Some(match common {
                None => names,
                Some(c) => c.intersection(&names).cloned().collect(),
            });
        }
        return Ok(common.unwrap_or_default());
    }
    let file = object::File::parse(bytes).map_err(|e| format!("is not an object file ({e})"))?;
    if file.format() == BinaryFormat::Elf {
        return Ok(file
            .dynamic_symbols()
            .filter(|s| s.is_definition() && s.is_global())
            .filter_map(|s| s.name().ok().map(str::to_string))
            .collect());
    }
    let strip = file.format() == BinaryFormat::MachO;
    let mut names = BTreeSet::new();
    let exports = file
        .exports()
        .map_err(|e| format!("has an unreadable export table ({e})"))?;
    for export in exports {
        let export = export.map_err(|e| format!("has an unreadable export table ({e})"))?;
        let object::NameOrOrdinal::Name(name) = export.name() else {
            continue;
        };
        let Ok(name) = std::str::from_utf8(name) else {
            continue;
        };
        let name = match name.strip_prefix('_') {
            Some(c_name) if strip => c_name,
            _ => name,
        };
        names.insert(name.to_string());
    }
    Ok(names)
}

/// What `--platforms` asked for: the platforms, and those of them named in the list (not
/// only implied by `all`).
#[derive(Clone, Debug, PartialEq)]
pub struct Requested {
    pub platforms: Vec<Platform>,
    pub named: Vec<Platform>,
}

impl Requested {
    /// `linux64,aarch64-linux`, `all` ...: every platform once, in the order of
    /// [`Platform::ALL`].
    pub fn parse(list: &str) -> Result<Requested, String> {
        let mut platforms = Vec::new();
        let mut named = Vec::new();
        for name in list.split(',').map(str::trim) {
            if name == "all" {
                platforms.extend(Platform::ALL);
                continue;
            }
            let Some(p) = Platform::from_folder(name) else {
                let known: Vec<_> = Platform::ALL.iter().map(|p| p.folder()).collect();
                return Err(format!(
                    "unknown platform \"{name}\": expected {} or all (see docs/platforms.md)",
                    known.join(", ")
                ));
            };
            platforms.push(p);
            named.push(p);
        }
        for list in [&mut platforms, &mut named] {
            list.sort();
            list.dedup();
        }
        Ok(Requested { platforms, named })
    }

    /// The platforms of an FMI 2.0 FMU: `all` means every platform FMI 2.0 has a folder for,
    /// and a platform named on its own that FMI 2.0 has no folder for is an error (the user
    /// asked for a binary the FMU cannot carry).
    pub fn fmi2(&self) -> Result<Vec<Platform>, String> {
        if let Some(p) = self.named.iter().find(|p| p.fmi2_folder().is_none()) {
            return Err(no_fmi2_folder(*p));
        }
        Ok(self
            .platforms
            .iter()
            .copied()
            .filter(|p| p.fmi2_folder().is_some())
            .collect())
    }
}

/// Why `platform` cannot go into an FMI 2.0 FMU.
fn no_fmi2_folder(platform: Platform) -> String {
    let folders: Vec<_> = Platform::ALL
        .iter()
        .filter_map(|p| p.fmi2_folder())
        .collect();
    format!(
        "{}: FMI 2.0 has no folder for aarch64 Linux (its binaries/ folders are {} only), so \
         only FMI 3.0 FMUs carry this binary (binaries/{}/): export with --fmi 3",
        platform.folder(),
        folders.join(", "),
        platform.folders3().join(", binaries/")
    )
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

    /// The binaries an FMI 2.0 FMU carries: those with an FMI 2.0 folder; an error when
    /// none is left.
    pub fn fmi2(&self) -> Result<Binaries, String> {
        let kept: Vec<_> = self
            .0
            .iter()
            .filter(|(p, _)| p.fmi2_folder().is_some())
            .cloned()
            .collect();
        match (kept.is_empty(), self.0.first()) {
            (true, Some((p, _))) => Err(format!(
                "no binary for the FMI 2.0 FMUs: {}",
                no_fmi2_folder(*p)
            )),
            _ => Ok(Binaries(kept)),
        }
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

/// The smallest shared libraries the checks accept, for tests: headers and export tables
/// written out by hand (no cross toolchain needed), exporting the given names.
#[cfg(test)]
pub(crate) mod fake {
    /// The functions both versions' binaries export.
    pub fn fmi_functions() -> Vec<&'static str> {
        let mut all = super::required_functions(super::FmiVersion::V2).to_vec();
        all.extend(super::required_functions(super::FmiVersion::V3));
        all
    }

    fn put(b: &mut [u8], at: usize, bytes: &[u8]) {
        b[at..at + bytes.len()].copy_from_slice(bytes);
    }

    /// A PE32+ image for `machine` with COFF `characteristics` (0x2022: an x86-64 DLL) and one
    /// section holding an export directory of `names`.
    pub fn pe(machine: u16, characteristics: u16, names: &[&str]) -> Vec<u8> {
        const SECTION_RVA: u32 = 0x1000;
        const SECTION_FILE: usize = 0x200;
        let n = names.len() as u32;
        // The export directory, then its tables and strings.
        let functions = 40u32;
        let name_pointers = functions + 4 * n;
        let ordinals = name_pointers + 4 * n;
        let mut strings = ordinals + 2 * n;
        let mut edata = vec![0u8; strings as usize];
        let mut text = Vec::new();
        let dll_name = SECTION_RVA + strings;
        text.extend(b"fsmc.dll\0");
        strings += 9;
        put(&mut edata, 12, &dll_name.to_le_bytes());
        put(&mut edata, 16, &1u32.to_le_bytes());
        put(&mut edata, 20, &n.to_le_bytes());
        put(&mut edata, 24, &n.to_le_bytes());
        put(&mut edata, 28, &(SECTION_RVA + functions).to_le_bytes());
        put(&mut edata, 32, &(SECTION_RVA + name_pointers).to_le_bytes());
        put(&mut edata, 36, &(SECTION_RVA + ordinals).to_le_bytes());
        for (i, name) in names.iter().enumerate() {
            let i4 = 4 * i as u32;
            // Code addresses outside the export directory (inside it they would be forwarders).
            let code = 0x3000 + i as u32;
            put(&mut edata, (functions + i4) as usize, &code.to_le_bytes());
            let at = SECTION_RVA + strings;
            put(&mut edata, (name_pointers + i4) as usize, &at.to_le_bytes());
            put(
                &mut edata,
                (ordinals + 2 * i as u32) as usize,
                &(i as u16).to_le_bytes(),
            );
            text.extend(name.as_bytes());
            text.push(0);
            strings += name.len() as u32 + 1;
        }
        edata.extend(text);
        let size = edata.len() as u32;
        let raw = size.div_ceil(0x200) * 0x200;
        let mut b = vec![0u8; SECTION_FILE];
        put(&mut b, 0, b"MZ");
        put(&mut b, 0x3c, &0x40u32.to_le_bytes());
        put(&mut b, 0x40, b"PE\0\0");
        put(&mut b, 0x44, &machine.to_le_bytes());
        put(&mut b, 0x46, &1u16.to_le_bytes());
        put(&mut b, 0x54, &0xf0u16.to_le_bytes());
        put(&mut b, 0x56, &characteristics.to_le_bytes());
        let optional = 0x58;
        put(&mut b, optional, &0x20bu16.to_le_bytes());
        put(&mut b, optional + 32, &0x1000u32.to_le_bytes());
        put(&mut b, optional + 36, &0x200u32.to_le_bytes());
        put(&mut b, optional + 56, &(SECTION_RVA + raw).to_le_bytes());
        put(&mut b, optional + 60, &(SECTION_FILE as u32).to_le_bytes());
        put(&mut b, optional + 108, &16u32.to_le_bytes());
        put(&mut b, optional + 112, &SECTION_RVA.to_le_bytes());
        put(&mut b, optional + 116, &size.to_le_bytes());
        let section = optional + 0xf0;
        put(&mut b, section, b".edata\0\0");
        put(&mut b, section + 8, &size.to_le_bytes());
        put(&mut b, section + 12, &SECTION_RVA.to_le_bytes());
        put(&mut b, section + 16, &raw.to_le_bytes());
        put(&mut b, section + 20, &(SECTION_FILE as u32).to_le_bytes());
        put(&mut b, section + 36, &0x4000_0040u32.to_le_bytes());
        edata.resize(raw as usize, 0);
        b.extend(edata);
        b
    }

    /// A 64-bit Mach-O image of `cpu` and `filetype` (6: a dylib) whose symbol table defines
    /// `names` as external absolute symbols (with the C compiler's `_` in front).
    pub fn mach_o(cpu: u32, filetype: u32, names: &[&str]) -> Vec<u8> {
        const HEADER: usize = 32;
        const SYMTAB: usize = 24;
        let symbols = HEADER + SYMTAB;
        let strings = symbols + 16 * names.len();
        let mut table = vec![0u8];
        let mut b = vec![0u8; strings];
        put(&mut b, 0, &0xfeed_facfu32.to_le_bytes());
        put(&mut b, 4, &cpu.to_le_bytes());
        put(&mut b, 12, &filetype.to_le_bytes());
        put(&mut b, 16, &1u32.to_le_bytes());
        put(&mut b, 20, &(SYMTAB as u32).to_le_bytes());
        put(&mut b, HEADER, &2u32.to_le_bytes());
        put(&mut b, HEADER + 4, &(SYMTAB as u32).to_le_bytes());
        put(&mut b, HEADER + 8, &(symbols as u32).to_le_bytes());
        put(&mut b, HEADER + 12, &(names.len() as u32).to_le_bytes());
        put(&mut b, HEADER + 16, &(strings as u32).to_le_bytes());
        for (i, name) in names.iter().enumerate() {
            let entry = symbols + 16 * i;
            put(&mut b, entry, &(table.len() as u32).to_le_bytes());
            // N_ABS | N_EXT
            b[entry + 4] = 0x03;
            table.push(b'_');
            table.extend(name.as_bytes());
            table.push(0);
        }
        put(&mut b, HEADER + 20, &(table.len() as u32).to_le_bytes());
        b.extend(table);
        b
    }

    /// A universal binary of `slices` (each a thin Mach-O image).
    pub fn fat(slices: &[Vec<u8>]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(0xcafe_babeu32.to_be_bytes());
        b.extend((slices.len() as u32).to_be_bytes());
        let mut offset = 8 + 20 * slices.len();
        for s in slices {
            b.extend(super::u32_le(s, 4).unwrap().to_be_bytes());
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_in_a_fixed_order() {
        use Platform::*;
        assert_eq!(
            Platform::parse_list("all").unwrap(),
            [Linux64, Win64, Darwin64, Aarch64Linux]
        );
        assert_eq!(
            Platform::parse_list("aarch64-linux,darwin64, linux64,darwin64").unwrap(),
            [Linux64, Darwin64, Aarch64Linux]
        );
        let e = Platform::parse_list("linux64,arm64-linux").unwrap_err();
        assert!(
            e.contains("\"arm64-linux\"")
                && e.contains("linux64, win64, darwin64, aarch64-linux or all"),
            "{e}"
        );
        assert!(Platform::parse_list("").is_err());
        // A name is its own folder in the cross build's tree.
        for p in Platform::ALL {
            assert_eq!(Platform::from_folder(p.folder()), Some(p));
        }
    }

    #[test]
    fn fmi2_and_fmi3_folders() {
        use Platform::*;
        let folders: Vec<_> = Platform::ALL
            .iter()
            .map(|p| (p.fmi2_folder(), p.folders3(), p.extension()))
            .collect();
        assert_eq!(
            folders,
            [
                (Some("linux64"), &["x86_64-linux"][..], "so"),
                (Some("win64"), &["x86_64-windows"][..], "dll"),
                (
                    Some("darwin64"),
                    &["x86_64-darwin", "aarch64-darwin"][..],
                    "dylib"
                ),
                (None, &["aarch64-linux"][..], "so"),
            ]
        );
        // The folders of the shared vocabulary crate (FMI 2.0 names no aarch64 Linux folder).
        use fsmc_fmi::FmiVersion::{V2, V3};
        use fsmc_fmi::{Arch, Os, binary_folder};
        assert_eq!(binary_folder(V2, Arch::Aarch64, Os::Linux), None);
        assert_eq!(
            binary_folder(V3, Arch::Aarch64, Os::Linux),
            Some(Aarch64Linux.folders3()[0])
        );
        assert_eq!(
            binary_folder(V2, Arch::X86_64, Os::Linux),
            Linux64.fmi2_folder()
        );
    }

    #[test]
    fn fmi2_takes_all_but_refuses_aarch64_linux_by_name() {
        use Platform::*;
        // `all`: every platform FMI 2.0 has a folder for, aarch64-linux left out.
        let all = Requested::parse("all").unwrap();
        assert_eq!(all.fmi2().unwrap(), [Linux64, Win64, Darwin64]);
        assert_eq!(all.platforms, Platform::ALL);
        assert!(all.named.is_empty());
        // Named (alone, with others, or besides `all`): refused, with the reason and the way out.
        for list in [
            "aarch64-linux",
            "linux64,aarch64-linux",
            "all,aarch64-linux",
        ] {
            let e = Requested::parse(list).unwrap().fmi2().unwrap_err();
            assert!(
                e.starts_with("aarch64-linux: FMI 2.0 has no folder for aarch64 Linux")
                    && e.contains("linux64, win64, darwin64 only")
                    && e.contains("binaries/aarch64-linux/")
                    && e.contains("--fmi 3"),
                "{list}: {e}"
            );
        }
        assert_eq!(
            Requested::parse("win64,linux64").unwrap().fmi2().unwrap(),
            [Linux64, Win64]
        );
    }

    #[test]
    fn fmi2_binaries_leave_aarch64_linux_out() {
        let both = Binaries(vec![
            (Platform::Linux64, PathBuf::from("a/linux64/libfsmc.so")),
            (
                Platform::Aarch64Linux,
                PathBuf::from("a/aarch64-linux/libfsmc.so"),
            ),
        ]);
        assert_eq!(both.fmi2().unwrap().platforms(), [Platform::Linux64]);
        let only = Binaries(vec![(
            Platform::Aarch64Linux,
            PathBuf::from("a/aarch64-linux/libfsmc.so"),
        )]);
        let e = only.fmi2().unwrap_err();
        assert!(
            e.starts_with("no binary for the FMI 2.0 FMUs: aarch64-linux: FMI 2.0 has no folder"),
            "{e}"
        );
    }

    /// A 64-bit little-endian ELF header of a shared object (ET_DYN) for `machine`, with no
    /// sections or symbols.
    fn elf_shared_object(machine: u16) -> Vec<u8> {
        let mut b = vec![0u8; 64];
        b[..8].copy_from_slice(b"\x7fELF\x02\x01\x01\0");
        b[16..18].copy_from_slice(&3u16.to_le_bytes());
        b[18..20].copy_from_slice(&machine.to_le_bytes());
        b[20..24].copy_from_slice(&1u32.to_le_bytes());
        b[52..54].copy_from_slice(&64u16.to_le_bytes());
        b[54..56].copy_from_slice(&56u16.to_le_bytes());
        b[58..60].copy_from_slice(&64u16.to_le_bytes());
        b
    }

    #[test]
    fn aarch64_linux_takes_only_an_aarch64_elf() {
        const EM_X86_64: u16 = 62;
        const EM_AARCH64: u16 = 183;
        let path = Path::new("lib");
        let arm = elf_shared_object(EM_AARCH64);
        let x86 = elf_shared_object(EM_X86_64);
        for (p, bytes, why) in [
            (Platform::Aarch64Linux, x86.clone(), "is built for X86_64"),
            (Platform::Linux64, arm.clone(), "is built for Aarch64"),
            // The right architecture, but none of the FMI functions.
            (
                Platform::Aarch64Linux,
                arm.clone(),
                "does not export 34 of the 34 FMI 2.0",
            ),
            (
                Platform::Aarch64Linux,
                pe(0xaa64, 0x2022),
                "is a Pe file, not ELF",
            ),
        ] {
            let e = p.check_binary(path, &bytes).unwrap_err();
            assert!(e.contains(why), "{p:?}: {e}");
            if p == Platform::Aarch64Linux {
                assert!(e.contains("binaries/aarch64-linux needs"), "{e}");
            }
        }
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
        fake::pe(machine, characteristics, &fake::fmi_functions())
    }

    fn mach_o(cpu: u32, filetype: u32) -> Vec<u8> {
        fake::mach_o(cpu, filetype, &fake::fmi_functions())
    }

    use fake::fat;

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

    /// win64 and darwin64 binaries are checked for the functions of each version, as the
    /// linux64 ELF file is: from their export tables (every slice of a universal binary).
    #[test]
    fn windows_and_mac_binaries_must_export_the_functions() {
        let path = Path::new("lib");
        let fmi2_only = super::required_functions(FmiVersion::V2).to_vec();
        let all = fake::fmi_functions();
        let without =
            |gone: &str| -> Vec<&str> { all.iter().copied().filter(|f| *f != gone).collect() };
        // Both versions' functions: accepted by both checks.
        let dll = fake::pe(0x8664, 0x2022, &all);
        let dylib = fat(&[
            fake::mach_o(CPU_TYPE_X86_64, 6, &all),
            fake::mach_o(CPU_TYPE_ARM64, 6, &all),
        ]);
        for bytes in [&dll, &dylib] {
            check_exports(path, bytes, FmiVersion::V2).unwrap();
            check_exports(path, bytes, FmiVersion::V3).unwrap();
        }
        Platform::Win64.check_binary(path, &dll).unwrap();
        Platform::Darwin64.check_binary(path, &dylib).unwrap();
        // The C names, without Mach-O's `_`.
        let names = exported_functions(&dylib).unwrap();
        assert!(
            names.contains("fmi3DoStep") && !names.contains("_fmi3DoStep"),
            "{names:?}"
        );
        // Without fmi2DoStep: refused for FMI 2.0 (at the header check already), named.
        let dll = fake::pe(0x8664, 0x2022, &without("fmi2DoStep"));
        let e = Platform::Win64.check_binary(path, &dll).unwrap_err();
        assert!(
            e.contains("does not export 1 of the 34 FMI 2.0 Co-Simulation functions (fmi2DoStep)"),
            "{e}"
        );
        // The FMI 2.0 functions only: a 2.0 FMU takes it, a 3.0 FMU does not.
        let dll = fake::pe(0x8664, 0x2022, &fmi2_only);
        Platform::Win64.check_binary(path, &dll).unwrap();
        let e = check_exports(path, &dll, FmiVersion::V3).unwrap_err();
        assert!(
            e.contains("does not export 75 of the 75 FMI 3.0 functions"),
            "{e}"
        );
        // A universal binary whose arm64 slice lacks fmi3Terminate.
        let dylib = fat(&[
            fake::mach_o(CPU_TYPE_X86_64, 6, &all),
            fake::mach_o(CPU_TYPE_ARM64, 6, &without("fmi3Terminate")),
        ]);
        Platform::Darwin64.check_binary(path, &dylib).unwrap();
        let e = check_exports(path, &dylib, FmiVersion::V3).unwrap_err();
        assert!(
            e.contains("1 of the 75 FMI 3.0 functions (fmi3Terminate)"),
            "{e}"
        );
        // A dylib whose symbols are not exported (no symbols at all).
        let bare = fake::mach_o(CPU_TYPE_X86_64, 6, &[]);
        let e = Platform::Darwin64.check_binary(path, &bare).unwrap_err();
        assert!(e.contains("does not export 34 of the 34"), "{e}");
    }
}
