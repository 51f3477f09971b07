//! gRPC code generation with no system `protoc`: protox parses the proto files in Rust and
//! tonic-prost-build generates from the descriptor set, which is also kept for reflection.

use std::path::PathBuf;

use prost::Message;

/// The presets are compiled into the binary: a file that does not parse fails the build
/// here, naming the error, instead of shipping a server with no scenarios.
fn check_scenarios() -> Result<(), Box<dyn std::error::Error>> {
    let path = "scenarios/scenarios.json";
    println!("cargo:rerun-if-changed={path}");
    let text = std::fs::read_to_string(path)?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{path} does not parse: {e}"))?;
    match doc.get("scenarios").and_then(serde_json::Value::as_object) {
        Some(all) if !all.is_empty() => Ok(()),
        _ => Err(format!("{path}: `scenarios` must be a non-empty object").into()),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    check_scenarios()?;
    let proto = "proto/zonoplan/v1/planner.proto";
    println!("cargo:rerun-if-changed={proto}");
    println!("cargo:rerun-if-changed=proto");
    let fds = protox::compile([proto], ["proto"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("zonoplan_descriptor.bin"), fds.encode_to_vec())?;
    tonic_prost_build::configure()
        .build_server(true)
        .build_client(true)
        .compile_fds(fds)?;
    Ok(())
}
