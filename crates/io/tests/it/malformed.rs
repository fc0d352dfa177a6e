//! The committed corpus of malformed files: each must give the expected typed error, naming the
//! file, without a panic.

use std::path::Path;

use morphoseg_io::FormatError;

use morphoseg_test_support::repo_testdata as testdata;

/// File, and a predicate on the error kind it must produce.
type Case = (&'static str, fn(&FormatError) -> bool);

const CASES: &[Case] = &[
    ("empty.obj", |e| matches!(e, FormatError::Empty)),
    ("empty.ply", |e| matches!(e, FormatError::Empty)),
    ("empty.off", |e| matches!(e, FormatError::Empty)),
    ("empty.stl", |e| matches!(e, FormatError::Empty)),
    ("random_bytes.ply", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("random_bytes.off", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("random_bytes.dat", |e| {
        matches!(e, FormatError::UnknownFormat(_))
    }),
    ("unknown_format.xyz", |e| {
        matches!(e, FormatError::UnknownFormat(_))
    }),
    ("ply_truncated_body.ply", |e| {
        matches!(e, FormatError::Truncated { index: 1, .. })
    }),
    ("ply_count_exceeds_file.ply", |e| {
        matches!(
            e,
            FormatError::CountExceedsFile {
                count: 4_000_000_000,
                ..
            }
        )
    }),
    ("ply_ascii_count_exceeds_file.ply", |e| {
        matches!(e, FormatError::CountExceedsFile { .. })
    }),
    ("ply_index_out_of_range.ply", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: 3, .. })
    }),
    ("ply_negative_index.ply", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: -1, .. })
    }),
    (
        "ply_nan.ply",
        |e| matches!(e, FormatError::Syntax { at: morphoseg_io::Location::Line(12), message } if message.contains("`vertex` element")),
    ),
    ("ply_inf_binary.ply", |e| {
        matches!(e, FormatError::NonFiniteCoordinate { vertex: 3, .. })
    }),
    ("ply_no_end_header.ply", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("ply_non_utf8_header.ply", |e| {
        matches!(e, FormatError::NotUtf8 { .. })
    }),
    (
        "ply_bad_number.ply",
        |e| matches!(e, FormatError::Syntax { at: morphoseg_io::Location::Line(12), message } if message.contains("`vertex` element")),
    ),
    ("ply_negative_list_length.ply", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("off_count_exceeds_file.off", |e| {
        matches!(e, FormatError::CountExceedsFile { .. })
    }),
    ("off_index_out_of_range.off", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: 7, .. })
    }),
    ("off_negative_index.off", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: -1, .. })
    }),
    ("off_infinite.off", |e| {
        matches!(e, FormatError::NonFiniteCoordinate { vertex: 1, .. })
    }),
    ("off_truncated.off", |e| {
        matches!(e, FormatError::Truncated { index: 1, .. })
    }),
    ("off_non_utf8.off", |e| {
        matches!(e, FormatError::NotUtf8 { .. })
    }),
    ("off_two_vertex_face.off", |e| {
        matches!(e, FormatError::TooFewVertices { count: 2, .. })
    }),
    ("off_binary.off", |e| {
        matches!(e, FormatError::Unsupported(_))
    }),
    // A forward reference: the index as written (1-based) and its line.
    ("obj_index_out_of_range.obj", |e| {
        matches!(
            e,
            FormatError::IndexOutOfRange {
                index: 4,
                at: Some(morphoseg_io::Location::Line(4)),
                ..
            }
        )
    }),
    ("obj_zero_index.obj", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: 0, .. })
    }),
    ("obj_negative_too_far.obj", |e| {
        matches!(e, FormatError::IndexOutOfRange { index: -4, .. })
    }),
    ("obj_nan.obj", |e| {
        matches!(e, FormatError::NonFiniteCoordinate { vertex: 1, .. })
    }),
    ("obj_non_utf8.obj", |e| {
        matches!(e, FormatError::NotUtf8 { .. })
    }),
    ("obj_bad_number.obj", |e| {
        matches!(e, FormatError::InvalidNumber { .. })
    }),
    ("obj_two_vertex_face.obj", |e| {
        matches!(e, FormatError::TooFewVertices { .. })
    }),
    ("obj_short_vertex.obj", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("stl_truncated.stl", |e| {
        matches!(e, FormatError::CountExceedsFile { count: 1000, .. })
    }),
    ("stl_count_exceeds_file.stl", |e| {
        matches!(e, FormatError::CountExceedsFile { .. })
    }),
    ("stl_solid_header_truncated.stl", |e| {
        matches!(e, FormatError::CountExceedsFile { count: 3, .. })
    }),
    ("stl_nan.stl", |e| {
        matches!(e, FormatError::NonFiniteCoordinate { .. })
    }),
    ("stl_too_short.stl", |e| {
        matches!(e, FormatError::Syntax { .. })
    }),
    ("stl_ascii_unterminated.stl", |e| {
        matches!(e, FormatError::Truncated { .. })
    }),
    ("stl_ascii_bad_number.stl", |e| {
        matches!(e, FormatError::InvalidNumber { .. })
    }),
];

#[test]
fn every_malformed_file_gives_its_typed_error_naming_the_file() {
    for (name, expected) in CASES {
        let path = testdata(&format!("malformed/{name}"));
        let error = morphoseg_io::read_mesh(&path).expect_err(name);
        assert!(
            expected(&error.kind),
            "{name}: unexpected error {:?}",
            error.kind
        );
        assert_eq!(error.path, path);
        let message = error.to_string();
        assert!(
            message.contains(name),
            "{name}: message does not name the file: {message}"
        );
        assert!(
            !message.contains('\n'),
            "{name}: message spans lines: {message}"
        );
    }
}

#[test]
fn corpus_and_case_list_agree() {
    let dir = testdata("malformed");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut listed: Vec<String> = CASES.iter().map(|(n, _)| (*n).to_string()).collect();
    listed.sort();
    assert_eq!(
        files,
        listed,
        "every file in {} needs a case here",
        dir.display()
    );
}

#[test]
fn missing_file_names_the_path() {
    let error = morphoseg_io::read_mesh(Path::new("/no/such/mesh.ply")).unwrap_err();
    assert!(matches!(error.kind, FormatError::Io(_)));
    assert!(error.to_string().starts_with("/no/such/mesh.ply: "));
}
