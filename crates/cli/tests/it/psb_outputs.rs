//! Issue 9 acceptance: `segment M --regions k --seg S -o M.ply` on the 38 shared PSB meshes (k from
//! the benchmark's `nSeg-ByModel.txt`) writes the same bytes as before the stage table was
//! introduced. The digests were recorded with the pipeline of commit e08a6f2, whose defaults
//! had no thickness contrast, no sharp-crease term and no part merge (`--merge-thickness 0`,
//! `--sharp 0`, `--part-merge 0`):
//! every stage and term added since must leave those outputs as they were when it is off.

use morphoseg_artifact::Digest;

use crate::{morphoseg, shared, succeeded};

/// Model id, BLAKE3 of the `.seg` and of the `.ply` (first 32 hex digits).
const EXPECTED: [(u32, &str, &str); 38] = [
    (
        1,
        "d9d9d1dcab268f83fcad6d42bfd764bd",
        "0d3444a72f13d97d19a31310b0e59373",
    ),
    (
        9,
        "a7a27c6536245740425e46386d82d794",
        "3da1ce4d37f3eb5b836270b48b83e752",
    ),
    (
        33,
        "332e48cb6d205188094bb2f186a66756",
        "dbe67662808a561b35666dfbdeea6a6a",
    ),
    (
        37,
        "fcb068c7eba250857c101f4ef6be319e",
        "d7d3d73c60fb0eac1c51a548e860f687",
    ),
    (
        52,
        "5c9b250d14f16a2e61ca51ca1df6c8fa",
        "d09262541b44a188bb8e5ef739222b34",
    ),
    (
        58,
        "023d3f89cccdb492fef0e7e36ac83d85",
        "2c817b68a3201ae8b1050a4bf0556737",
    ),
    (
        73,
        "52aa613c9c248d7df111d78708cf3964",
        "ae830b97605b2507ce270579dfb613a4",
    ),
    (
        74,
        "7116681fade0c281956efe32e19dd3ef",
        "722febcd78be580dfcf97681dfcf8bb5",
    ),
    (
        92,
        "ee751781ae8c66397a485d5d521bdb7b",
        "fd0d15de09d4dce3aed81bd27b7b5639",
    ),
    (
        98,
        "57ea1813c5b62a325a8f1986bebb541f",
        "8740fcd9d79493e1d1215dd10b0ed378",
    ),
    (
        111,
        "7dc555d3190b5591b7b47c4d8c11622d",
        "f1ebc4e0fdf4c3e7e5dd871b5fa005a7",
    ),
    (
        114,
        "06b2f2bbdbc57cdf3d5c836a45ecaa66",
        "9a8a0346ed605cfa7ef421c48151b845",
    ),
    (
        124,
        "f0df4fa9558c49139d1e6938e5e8589c",
        "7bf939f5c4bdd657589a7736c27b3a23",
    ),
    (
        125,
        "8490859cbd48560c1b81708bd139d40f",
        "25373b9cddcd3311f0f94e9b0125185d",
    ),
    (
        142,
        "82fbfd4c88d9da46ea26c4569d924c53",
        "40b8aac60e8432ed88ac2310f5fbeb88",
    ),
    (
        143,
        "43cf10e3e41d28fa6390d231312ce7f0",
        "fc96849fed465bf0a8f832592e994754",
    ),
    (
        175,
        "c0821085fcc4b06036357f6c961485e6",
        "603aee97aea04663ec9970ef32a57cd8",
    ),
    (
        180,
        "68edc3a6154cf64f908b282d5b2d0111",
        "024068834281a88eb31f3eb92af49837",
    ),
    (
        185,
        "9a7d9fe8882939d9710bdc457a097657",
        "18306c7fb9e97447991941fb6313b132",
    ),
    (
        200,
        "b2f427d8561b6975da5f9f652fe1348e",
        "f187f15369453ae25248402587bc1010",
    ),
    (
        203,
        "0624e403a67eb09fb92784fb5a3fa98e",
        "a6f6fc7d26e2a90741a23b235c3f688b",
    ),
    (
        214,
        "21c04e2e9dc7a03986c837dc8b4f7bd6",
        "e5388b273f41a4735e8d041e5902197f",
    ),
    (
        236,
        "b62daf45bd23455991ba9f279f285bf1",
        "0287d6ba46875bb447f48ba1f10b1bf0",
    ),
    (
        237,
        "ee8c46a565532d6a13e2480ee65921d7",
        "e30515151ee4a2a88f2ea1999c411774",
    ),
    (
        257,
        "12210b45914c24cac7f12c684a79c34a",
        "a32630912c56549a333c075fb7ed799a",
    ),
    (
        260,
        "55320b7f66ab9ee3565a489e7a8203cc",
        "73d5ac37d76489d3e817e5bd147b5670",
    ),
    (
        293,
        "2c24e3dda83ee14a860a78b66fd5e4ac",
        "7fbbbbd42712a790ad8bbceb8751e8f3",
    ),
    (
        298,
        "f2edeafcc7ea9aeb2ceca7af34efca7a",
        "43411d29a8226580347541a105f3cab4",
    ),
    (
        309,
        "08bf72893641d4790960500210d2ff0b",
        "0ad7df42005db108b4a4395f0504ffdd",
    ),
    (
        310,
        "1a2a61f47c9805f6b82cc8000e890780",
        "2183a23e57843ae5b41ae31a91dec710",
    ),
    (
        324,
        "78c5b12ea5e6dd30e10e5c922d1f2c9c",
        "60109d5c8e75661604a9587c3cbf3753",
    ),
    (
        337,
        "478ae6c124f7ef0ff4bb29d6aad464cd",
        "e319a2c102327917ac0647bd523fe5e7",
    ),
    (
        341,
        "eabc819a5994c32121e0ed2aa748a44b",
        "5fa52c3be91910c177839dcc341d1b68",
    ),
    (
        353,
        "b8029e1a94848fe2a3ba685fb5145c82",
        "51a8f8b00c9ea30b15ff639132ca9cfc",
    ),
    (
        367,
        "0a8ac7edd9763791ba4c361b3eed4745",
        "56bdaada5d75b4931f5360642de4e461",
    ),
    (
        378,
        "3849f998b498d0d6e3b25be8ac53ae18",
        "e49a11b8de73284e6a91b9b61976b884",
    ),
    (
        386,
        "5335c116a268b59a11078156f5607cf9",
        "bf48a1253bbf4907312740ff134b84b1",
    ),
    (
        398,
        "fc9569aba6811ed6325ad38c6d67006e",
        "ddf6d677e04e7c9c2612187130ced301",
    ),
];

fn digest(path: &std::path::Path) -> String {
    Digest::of_bytes(&std::fs::read(path).unwrap()).to_hex()[..32].to_owned()
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn segment_outputs_are_byte_identical_on_the_psb_subset() {
    let data = shared("psb/data");
    let k_file = std::fs::read_to_string(data.join("../parameters/nSeg-ByModel.txt")).unwrap();
    let k: Vec<&str> = k_file.split_whitespace().collect();
    let dir = tempfile::tempdir().unwrap();
    let mismatches: Vec<String> = std::thread::scope(|scope| {
        let chunks: Vec<_> = EXPECTED
            .chunks(EXPECTED.len().div_ceil(2))
            .map(|chunk| {
                let (data, k, dir) = (&data, &k, dir.path());
                scope.spawn(move || {
                    let mut bad = Vec::new();
                    for &(model, seg_digest, ply_digest) in chunk {
                        let mesh = data.join(format!("off/{model}.off"));
                        let seg = dir.join(format!("{model}.seg"));
                        let ply = dir.join(format!("{model}.ply"));
                        let out = morphoseg(&[
                            "segment",
                            mesh.to_str().unwrap(),
                            "--regions",
                            k[model as usize - 1],
                            "--merge-thickness",
                            "0",
                            "--sharp",
                            "0",
                            "--part-merge",
                            "0",
                            "--seg",
                            seg.to_str().unwrap(),
                            "-o",
                            ply.to_str().unwrap(),
                        ]);
                        succeeded(&out);
                        for (what, path, expected) in
                            [("seg", &seg, seg_digest), ("ply", &ply, ply_digest)]
                        {
                            let found = digest(path);
                            if found != expected {
                                bad.push(format!(
                                    "model {model} {what}: {found}, expected {expected}"
                                ));
                            }
                        }
                    }
                    bad
                })
            })
            .collect();
        chunks.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(mismatches.is_empty(), "{mismatches:#?}");
}
