//! Compile the log's protobuf schemas (`proto/`) with protox (no `protoc` needed): Rust types
//! with prost-build, and for every schema a serialized `FileDescriptorSet` (its file and
//! everything it imports, dependencies first) that the log stores in its schema record.

use prost::Message;
use prost_types::{FileDescriptorProto, FileDescriptorSet};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The `.proto` files, relative to `proto/`.
const FILES: [&str; 7] = [
    "hybrid_attitude/types.proto",
    "hybrid_attitude/messages.proto",
    "foxglove/Vector3.proto",
    "foxglove/Quaternion.proto",
    "foxglove/Pose.proto",
    "foxglove/PoseInFrame.proto",
    "foxglove/FrameTransform.proto",
];

/// The schemas a log uses: (full message name, the file that declares it).
const SCHEMAS: [(&str, &str); 7] = [
    ("hybrid_attitude.Truth", "hybrid_attitude/messages.proto"),
    (
        "hybrid_attitude.AttitudeSample",
        "hybrid_attitude/messages.proto",
    ),
    ("hybrid_attitude.Control", "hybrid_attitude/messages.proto"),
    ("hybrid_attitude.Logic", "hybrid_attitude/messages.proto"),
    ("hybrid_attitude.Jump", "hybrid_attitude/messages.proto"),
    ("foxglove.FrameTransform", "foxglove/FrameTransform.proto"),
    ("foxglove.PoseInFrame", "foxglove/PoseInFrame.proto"),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto");
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    let paths: Vec<PathBuf> = FILES
        .iter()
        .map(|f| PathBuf::from("proto").join(f))
        .collect();
    let mut compiled = protox::Compiler::new(["proto"])?;
    compiled
        .include_imports(true)
        .include_source_info(true)
        .open_files(&paths)?;
    let set = compiled.file_descriptor_set();
    prost_build::Config::new().compile_fds(set.clone())?;

    // The schema records carry the definitions without their comments (which would
    // multiply their size by five): the units are in the field names, the comments in
    // proto/.
    let files: BTreeMap<String, FileDescriptorProto> = set
        .file
        .into_iter()
        .map(|mut f| {
            f.source_code_info = None;
            (f.name().to_string(), f)
        })
        .collect();
    for (schema, file) in SCHEMAS {
        let mut ordered = Vec::new();
        add_with_imports(file, &files, &mut ordered);
        let set = FileDescriptorSet { file: ordered };
        std::fs::write(out.join(format!("{schema}.fds")), set.encode_to_vec())?;
    }
    Ok(())
}

/// Push `name`'s imports (recursively) and then `name` itself, each once.
fn add_with_imports(
    name: &str,
    files: &BTreeMap<String, FileDescriptorProto>,
    ordered: &mut Vec<FileDescriptorProto>,
) {
    if ordered.iter().any(|f| f.name() == name) {
        return;
    }
    if let Some(file) = files.get(name) {
        for dep in &file.dependency {
            add_with_imports(dep, files, ordered);
        }
        ordered.push(file.clone());
    }
}
