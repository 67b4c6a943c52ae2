//! include/linkage.h is what cbindgen makes of src/lib.rs: fails when the committed header is out of
//! date (run with LINKAGE_BLESS=1 to rewrite it).

#[test]
fn header_is_up_to_date() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).expect("cbindgen.toml");
    let mut made = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut made);
    let path = format!("{dir}/include/linkage.h");
    if std::env::var_os("LINKAGE_BLESS").is_some() {
        std::fs::write(&path, &made).expect("write include/linkage.h");
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == made,
        "include/linkage.h is out of date with src/lib.rs: run `LINKAGE_BLESS=1 cargo test -p linkage-capi --test header`"
    );
}
