//! Finds the installed Intel Embree (4 or 3) and generates its bindings.
//!
//! Search order: `EMBREE_DIR` (`$EMBREE_DIR/include`, `$EMBREE_DIR/lib`), then
//! `pkg-config embree4` / `embree3`, then the standard include directories.
//! Debian 12's `libembree-dev` (3.13) ships no `.pc` file, so the last step is
//! the one that finds it there. The major version is read from the header
//! (`RTC_VERSION_MAJOR`) and exported as `cfg(embree4)` or `cfg(embree3)`.

use std::env;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(embree3)");
    println!("cargo::rustc-check-cfg=cfg(embree4)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=ffi/embree.h");
    println!("cargo::rerun-if-env-changed=EMBREE_DIR");
    println!("cargo::rerun-if-env-changed=PKG_CONFIG_PATH");
    if env::var_os("CARGO_FEATURE_EMBREE").is_some() {
        #[cfg(feature = "embree")]
        embree::configure();
    }
}

#[cfg(feature = "embree")]
mod embree {
    use std::env;
    use std::path::{Path, PathBuf};
    use std::process::Command;

    /// An Embree installation: where its headers and library are, and which major version.
    struct Install {
        major: u32,
        version: String,
        include_dir: PathBuf,
        lib_dirs: Vec<PathBuf>,
        found_by: String,
    }

    const STANDARD_INCLUDE_DIRS: &[&str] = &["/usr/include", "/usr/local/include", "/opt/homebrew/include"];

    pub fn configure() {
        let install = find().unwrap_or_else(|tried| fail(&tried));
        let lib = if install.major >= 4 { "embree4" } else { "embree3" };
        println!(
            "cargo::warning=snell: linking Embree {} ({}, headers in {})",
            install.version,
            install.found_by,
            install.include_dir.display()
        );
        for dir in &install.lib_dirs {
            println!("cargo::rustc-link-search=native={}", dir.display());
        }
        println!("cargo::rustc-link-lib=dylib={lib}");
        println!("cargo::rustc-cfg={lib}");
        println!("cargo::metadata=version={}", install.version);
        generate_bindings(&install);
    }

    /// Tries each source in turn; on failure returns what was tried, for the error message.
    fn find() -> Result<Install, Vec<String>> {
        let mut tried = Vec::new();
        if let Some(dir) = env::var_os("EMBREE_DIR") {
            let dir = PathBuf::from(dir);
            let include = dir.join("include");
            match header_in(&include) {
                Some((major, version)) => {
                    return Ok(Install {
                        major,
                        version,
                        include_dir: include,
                        lib_dirs: vec![dir.join("lib"), dir.join("lib64")],
                        found_by: "EMBREE_DIR".into(),
                    });
                }
                None => tried.push(format!(
                    "EMBREE_DIR={} (no embree4/rtcore.h or embree3/rtcore.h under {})",
                    dir.display(),
                    include.display()
                )),
            }
        }
        for name in ["embree4", "embree3"] {
            match pkg_config(name) {
                Some(install) => return Ok(install),
                None => tried.push(format!("pkg-config {name}")),
            }
        }
        for dir in STANDARD_INCLUDE_DIRS {
            if let Some((major, version)) = header_in(Path::new(dir)) {
                return Ok(Install {
                    major,
                    version,
                    include_dir: PathBuf::from(dir),
                    lib_dirs: Vec::new(),
                    found_by: "standard include path".into(),
                });
            }
        }
        tried.push(format!("headers in {}", STANDARD_INCLUDE_DIRS.join(", ")));
        Err(tried)
    }

    fn pkg_config(name: &str) -> Option<Install> {
        let run = |flag: &str| -> Option<String> {
            let out = Command::new("pkg-config").args([flag, name]).output().ok()?;
            out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        };
        let cflags = run("--cflags-only-I")?;
        let libs = run("--libs-only-L").unwrap_or_default();
        let mut include_dirs: Vec<PathBuf> =
            cflags.split_whitespace().filter_map(|f| f.strip_prefix("-I")).map(PathBuf::from).collect();
        include_dirs.extend(STANDARD_INCLUDE_DIRS.iter().map(PathBuf::from));
        let lib_dirs: Vec<PathBuf> =
            libs.split_whitespace().filter_map(|f| f.strip_prefix("-L")).map(PathBuf::from).collect();
        // The .pc file may point at .../include/embree4 or at .../include.
        include_dirs.iter().find_map(|dir| {
            let candidates = [dir.clone(), dir.parent().map(Path::to_path_buf).unwrap_or_default()];
            candidates.into_iter().find_map(|d| {
                let (major, version) = header_in(&d)?;
                let wanted = if name == "embree4" { 4 } else { 3 };
                (major == wanted).then(|| Install {
                    major,
                    version,
                    include_dir: d,
                    lib_dirs: lib_dirs.clone(),
                    found_by: format!("pkg-config {name}"),
                })
            })
        })
    }

    /// Looks for `embree4/rtcore_config.h`, then `embree3/rtcore_config.h`, under `include`,
    /// and reads the version macros from it.
    fn header_in(include: &Path) -> Option<(u32, String)> {
        ["embree4", "embree3"].iter().find_map(|sub| {
            let text = std::fs::read_to_string(include.join(sub).join("rtcore_config.h")).ok()?;
            let number = |name: &str| -> Option<u32> {
                text.lines().find_map(|line| {
                    let rest = line.trim().strip_prefix("#define")?.trim_start();
                    let value = rest.strip_prefix(name)?;
                    value.starts_with(char::is_whitespace).then(|| value.trim().parse().ok())?
                })
            };
            let major = number("RTC_VERSION_MAJOR")?;
            let minor = number("RTC_VERSION_MINOR").unwrap_or(0);
            let patch = number("RTC_VERSION_PATCH").unwrap_or(0);
            Some((major, format!("{major}.{minor}.{patch}")))
        })
    }

    fn generate_bindings(install: &Install) {
        let mut builder = bindgen::Builder::default()
            .header("ffi/embree.h")
            .clang_arg(format!("-I{}", install.include_dir.display()))
            .allowlist_function("rtc.*")
            .allowlist_type("RTC.*")
            .allowlist_var("RTC_.*")
            // A cast macro that bindgen cannot evaluate; the Rust side defines it as u32::MAX.
            .blocklist_item("RTC_INVALID_GEOMETRY_ID")
            .default_enum_style(bindgen::EnumVariation::Consts)
            .prepend_enum_name(false)
            .layout_tests(true)
            .derive_default(true)
            .generate_comments(false)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
        if install.major >= 4 {
            builder = builder.clang_arg("-DSNELL_EMBREE4");
        }
        let bindings = builder.generate().unwrap_or_else(|e| {
            panic!(
                "snell: bindgen could not read the Embree {} headers in {}: {e}\n\
                 bindgen needs libclang: apt-get install libclang-dev",
                install.version,
                install.include_dir.display()
            )
        });
        let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR")).join("embree_sys.rs");
        bindings.write_to_file(&out).expect("write Embree bindings to OUT_DIR");
    }

    fn fail(tried: &[String]) -> ! {
        eprintln!(
            "\nerror: snell could not find Intel Embree (tried: {}).\n\
             \n\
             Install it (Debian/Ubuntu): apt-get install libembree-dev libclang-dev pkg-config\n\
             or point EMBREE_DIR at an Embree 3 or 4 installation (with include/ and lib/),\n\
             or build the pure-Rust backend only: cargo build --no-default-features\n",
            tried.join("; ")
        );
        std::process::exit(1);
    }
}
