//! The rasterizer's pictures, checked by their pixels: size, background, the region colours
//! that are visible, borders, and adjacent regions in different colours.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;

use morphoseg_render::{Image, RenderOptions, region_colours, render, upright_axis};
use morphoseg_test_support::shapes;

fn colours(rgb: &[u8]) -> BTreeSet<[u8; 3]> {
    rgb.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
}

#[test]
fn a_sphere_in_four_regions_shows_four_hues_and_borders() {
    let mesh = shapes::icosphere(4);
    // Quadrants by the signs of x and z: every view sees at least two of them.
    let labels: Vec<u32> = (0..mesh.faces.len())
        .map(|f| {
            let t = mesh.triangle(f);
            let (x, z) = (t[0][0] + t[1][0] + t[2][0], t[0][2] + t[1][2] + t[2][2]);
            u32::from(x > 0.0) + 2 * u32::from(z > 0.0)
        })
        .collect();
    let options = RenderOptions {
        width: 800,
        height: 200,
        views: 4,
        up: None,
    };
    let image = render(&mesh, Some(&labels), &options).unwrap();
    assert_eq!(
        (image.width, image.height, image.rgb.len()),
        (800, 200, 3 * 800 * 200)
    );
    // Corners are background.
    assert_eq!(&image.rgb[..3], &[255, 255, 255]);
    let region = region_colours(&mesh, &labels);
    // A pixel shows region r when it is a shade of r's colour (same hue ratios up to rounding).
    let shows = |colour: [u8; 3], base: [u8; 3]| {
        let s = f64::from(colour[0]) / f64::from(base[0].max(1));
        (0..3).all(|i| (f64::from(colour[i]) - s * f64::from(base[i])).abs() <= 2.0)
            && colour != [255, 255, 255]
    };
    let seen = colours(&image.rgb);
    for (r, &base) in region.iter().enumerate() {
        assert!(
            seen.iter().any(|&c| shows(c, base)),
            "region {r} is not visible"
        );
    }
    assert!(seen.contains(&[25, 25, 25]), "no region border drawn");
    // Without labels: one grey, shaded, no borders.
    let plain = render(&mesh, None, &options).unwrap();
    assert!(!colours(&plain.rgb).contains(&[25, 25, 25]));
}

#[test]
fn adjacent_regions_differ_even_past_the_palette() {
    // 60 bands around a torus: more regions than palette entries.
    let mesh = shapes::torus(1.0, 0.3, 120, 16);
    let labels: Vec<u32> = (0..mesh.faces.len() as u32).map(|f| (f / 32) / 2).collect();
    let colour = region_colours(&mesh, &labels);
    for f in 0..mesh.faces.len() {
        let next = (f + 64) % mesh.faces.len();
        let (a, b) = (labels[f] as usize, labels[next] as usize);
        if a != b {
            assert_ne!(colour[a], colour[b], "regions {a} and {b}");
        }
    }
    assert!(render(&mesh, Some(&labels[..5]), &RenderOptions::default()).is_err());
    assert!(
        render(
            &mesh,
            None,
            &RenderOptions {
                width: 10,
                height: 10,
                views: 4,
                up: None,
            }
        )
        .is_err()
    );
}

#[test]
fn the_upright_axis_is_the_longest_side_unless_asked() {
    // A box long in x, short in z.
    let mut mesh = shapes::axis_cube([0.0; 3], 1.0);
    for p in &mut mesh.positions {
        *p = [3.0 * p[0], p[1], 0.5 * p[2]];
    }
    assert_eq!(upright_axis(&mesh), 0);
    let draw = |up| {
        let options = RenderOptions {
            width: 800,
            height: 200,
            views: 4,
            up,
        };
        render(&mesh, None, &options).unwrap()
    };
    let auto = draw(None);
    assert_eq!(auto, draw(Some(0)));
    let standing = draw(Some(1));
    assert_ne!(auto, standing);
    // The second view (a quarter turn) looks along the axis after the upright one. Standing
    // on y it shows x across: wider than tall; upright on x it shows z across: taller.
    let (columns, rows) = extent(&standing, 200..400);
    assert!(columns > 2 * rows, "{columns} × {rows}");
    let (columns, rows) = extent(&auto, 200..400);
    assert!(rows > 2 * columns, "{columns} × {rows}");
}

/// Columns and rows holding a non-white pixel within the columns `tile`.
fn extent(image: &Image, tile: std::ops::Range<usize>) -> (usize, usize) {
    let width = image.width as usize;
    let drawn = |x: usize, y: usize| image.rgb[3 * (y * width + x)..][..3] != [255, 255, 255];
    let columns = tile
        .clone()
        .filter(|&x| (0..image.height as usize).any(|y| drawn(x, y)))
        .count();
    let rows = (0..image.height as usize)
        .filter(|&y| tile.clone().any(|x| drawn(x, y)))
        .count();
    (columns, rows)
}

#[test]
fn images_side_by_side_keep_their_pixels_on_a_white_ground() {
    let red = Image {
        width: 2,
        height: 1,
        rgb: vec![255, 0, 0, 255, 0, 0],
    };
    let blue = Image {
        width: 1,
        height: 2,
        rgb: vec![0, 0, 255, 0, 0, 254],
    };
    let both = Image::side_by_side(&[red, blue]);
    assert_eq!((both.width, both.height), (3, 2));
    #[rustfmt::skip]
    let expected = vec![
        255, 0, 0,     255, 0, 0,     0, 0, 255,
        255, 255, 255, 255, 255, 255, 0, 0, 254,
    ];
    assert_eq!(both.rgb, expected);
    assert_eq!(Image::side_by_side(&[]).rgb, Vec::<u8>::new());
}
