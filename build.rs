//! Compiles `proto/kinserve/v1/*.proto` into Rust (prost messages, tonic clients and
//! servers) with protox, so no system `protoc` is needed, and writes the encoded
//! file descriptor set to `$OUT_DIR/kinserve_descriptor.bin` for gRPC reflection.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let proto = "kinserve/v1/kinserve.proto";
    println!("cargo:rerun-if-changed=proto");
    let mut compiler = protox::Compiler::new(["proto"])?;
    compiler.include_source_info(true).include_imports(true);
    compiler.open_file(proto)?;
    let out_dir = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(
        out_dir.join("kinserve_descriptor.bin"),
        compiler.encode_file_descriptor_set(),
    )?;
    tonic_prost_build::configure()
        .build_client(true)
        .build_server(true)
        .codec_path("crate::api::wire::codec::KinCodec")
        .compile_fds(compiler.file_descriptor_set())?;
    Ok(())
}
