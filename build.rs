//! With the cargo feature `petsc`, find the system's PETSc through pkg-config and link it;
//! without it, nothing.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "petsc")]
    petsc();
}

#[cfg(feature = "petsc")]
fn petsc() {
    if let Err(e) = pkg_config::Config::new()
        // 3.18 to 3.21: the tolerance calls rely on PETSC_DEFAULT keeping a value, which
        // PETSc 3.22 changed to resetting it.
        .range_version("3.18".."3.22")
        .probe("PETSc")
    {
        eprintln!(
            "vertebrox: the feature `petsc` needs PETSc 3.18 to 3.21 with its pkg-config file \
             (Debian: apt-get install petsc-dev pkg-config): {e}"
        );
        std::process::exit(1);
    }
}
