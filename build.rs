//! Gives the shared library a SONAME on Linux (libspherize.so.0, the ABI's
//! major version), so that programs linked against it record that name and
//! the installed symlink chain (libspherize.so -> .so.0 -> .so.0.1.0) works.
//!
//! A plain `cargo build --release` writes only target/release/libspherize.so;
//! a C program linked against it records NEEDED libspherize.so.0, which the
//! loader would not find there. So this script also puts the link
//! libspherize.so.0 -> libspherize.so in cargo's output folder (the profile
//! folder, three levels above OUT_DIR: <target>/<profile>/build/<pkg>/out),
//! and `-L target/release -lspherize` with `LD_LIBRARY_PATH=target/release`
//! (or `-Wl,-rpath,...`) runs. The link is relative, so it is valid as soon
//! as cargo has written the library.

use std::path::{Path, PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // tests/c_consumer.rs compiles C with the `cc` crate outside a build
    // script, where cc needs the target triple spelled out.
    if let Ok(target) = std::env::var("TARGET") {
        println!("cargo:rustc-env=SPHERIZE_BUILD_TARGET={target}");
    }
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "linux" {
        // The ABI major version: 0 until 1.0, then the crate's major version.
        let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap_or_else(|_| "0".into());
        let soname = format!("libspherize.so.{major}");
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,{soname}");
        if let Some(dir) = profile_dir() {
            soname_link(&dir, &soname);
        }
    }
}

/// Cargo's output folder of this build (where libspherize.so is written), if
/// OUT_DIR has the layout <profile>/build/<package-hash>/out.
fn profile_dir() -> Option<PathBuf> {
    let out = PathBuf::from(std::env::var_os("OUT_DIR")?);
    let pkg = out.parent()?;
    let build = pkg.parent()?;
    if out.file_name()? != "out" || build.file_name()? != "build" {
        return None;
    }
    Some(build.parent()?.to_path_buf())
}

/// `dir/soname -> libspherize.so`, unless a file of that name is already
/// there (an existing correct link is left alone).
fn soname_link(dir: &Path, soname: &str) {
    let link = dir.join(soname);
    match std::fs::read_link(&link) {
        Ok(target) if target == Path::new("libspherize.so") => return,
        Ok(_) => {
            let _ = std::fs::remove_file(&link);
        }
        Err(_) if link.exists() => return,
        Err(_) => {}
    }
    #[cfg(unix)]
    if let Err(e) = std::os::unix::fs::symlink("libspherize.so", &link) {
        println!(
            "cargo:warning=cannot create {} -> libspherize.so: {e}",
            link.display()
        );
    }
}
