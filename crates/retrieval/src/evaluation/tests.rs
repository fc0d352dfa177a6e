//! Fragment scores on hand-checked distance matrices, and a collection's sets.

use morphoseg_mesh::descriptors::{DescriptorLayout, Frame, RegionDescriptor};

use super::*;

#[test]
fn fragment_scores_count_the_source_first_and_the_class_of_the_next() {
    // Models 0 and 1 are of class 0, model 2 of class 1; fragments cut from 0 and from 2.
    let classes = [0, 0, 1];
    let sources = [0, 2];
    #[rustfmt::skip]
    let matrix = [
        0.1, 0.2, 0.3, // source first; then model 1, of its class
        0.1, 0.5, 0.3, // model 0 first; then model 0 again, of another class
    ];
    let all = [0, 1, 2];
    let scores = |queries: &[usize], database: &[usize]| {
        fragment_scores(&fragment_outcomes(
            &matrix, 3, &sources, &classes, queries, database,
        ))
    };
    assert_eq!(scores(&all, &all), (0.5, 0.5, 2));
    // Only the fragments whose source is a query count.
    assert_eq!(scores(&[0, 1], &all), (1.0, 1.0, 1));
    // Against models 1 and 2 only: model 1 ranks before source 0 (of its class); source 2
    // ranks first, and then model 1, of another class.
    assert_eq!(scores(&all, &[1, 2]), (0.5, 0.5, 2));
}

#[test]
fn the_mean_over_sets_leaves_out_sets_without_fragments() {
    let set = |fragments, source_first| SetScores {
        name: String::new(),
        fragments,
        source_first,
        class_first: 0.0,
    };
    let sets = [set(10, 0.9), set(0, 0.0), set(3, 0.6)];
    let mean = mean_over_sets(&sets, |s| s.source_first).unwrap();
    assert!((mean - 0.75).abs() < 1e-12, "{mean}");
    assert_eq!(mean_over_sets(&[set(0, 0.0)], |s| s.source_first), None);
}

const LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 4,
    beta: 4,
    rho: 4,
    egi_level: 0,
    shape_index: 4,
    d2: 4,
};

/// A described object whose histograms are all `1` in bin `peak % bins`, with two regions.
fn object(peak: usize) -> Descriptors {
    let histograms = |shift: usize| {
        let mut values = vec![0.0f32; LAYOUT.len()];
        for part in morphoseg_mesh::descriptors::Part::ALL {
            let range = LAYOUT.range(part);
            values[range.start + (peak + shift) % range.len()] = 1.0;
        }
        values
    };
    let frame = Frame {
        scale: 1.0,
        ..Frame::default()
    };
    Descriptors {
        object_layout: LAYOUT,
        region_layout: LAYOUT,
        frame,
        object: histograms(0),
        area: 1.0,
        regions: (0..2)
            .map(|label| RegionDescriptor {
                label,
                area_fraction: 0.5,
                frame,
                shape: histograms(label as usize + 1),
                ..RegionDescriptor::default()
            })
            .collect(),
        ..Descriptors::default()
    }
}

#[test]
fn a_collection_scores_each_fragment_set_and_their_mean() {
    let models: Vec<Descriptors> = (0..4).map(object).collect();
    let sets = vec![
        FragmentSet {
            name: "copies".into(),
            fragments: vec![(0, object(0)), (2, object(2))],
        },
        FragmentSet {
            name: "misplaced".into(),
            // Each is a copy of another model than its source.
            fragments: vec![(1, object(3)), (3, object(1)), (0, object(2))],
        },
        FragmentSet {
            name: "empty".into(),
            fragments: Vec::new(),
        },
    ];
    let collection = Collection::new(vec![0, 0, 1, 1], models, sets).unwrap();
    assert_eq!(collection.fragments(), 5);
    let all = [0, 1, 2, 3];
    let row = collection.score(&ModeWeights::default(), None, &all, &all);
    let names: Vec<&str> = row.sets.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["copies", "misplaced", "empty"]);
    let counts: Vec<usize> = row.sets.iter().map(|s| s.fragments).collect();
    assert_eq!(counts, [2, 3, 0]);
    assert_eq!(row.sets[0].source_first, 1.0);
    assert_eq!(row.sets[1].source_first, 0.0);
    // The mean over the two sets with fragments, each set alike.
    assert_eq!(row.source_first, Some(0.5));
    // Only fragments of the queries count: model 0's in both sets.
    let row = collection.score(&ModeWeights::default(), None, &[0], &all);
    let counts: Vec<usize> = row.sets.iter().map(|s| s.fragments).collect();
    assert_eq!(counts, [1, 1, 0]);
}

#[test]
fn a_view_of_its_source_brings_a_fragment_home() {
    let models: Vec<Descriptors> = (0..4).map(object).collect();
    // Open fragments of models 1 and 3 (compared region by region) that look like other
    // models (2 and 0) and like nothing else; a closed copy of model 2 said to come from 1.
    let open = |peak| Descriptors {
        boundary_fraction: 0.1,
        ..object(peak)
    };
    let sets = vec![
        FragmentSet {
            name: "scans".into(),
            fragments: vec![(1, open(2)), (3, open(0))],
        },
        FragmentSet {
            name: "closed".into(),
            fragments: vec![(1, object(2))],
        },
    ];
    let mut collection = Collection::new(vec![0, 0, 1, 1], models, sets).unwrap();
    let all = [0, 1, 2, 3];
    let before = collection.score(&ModeWeights::default(), None, &all, &all);
    assert_eq!(before.sets[0].source_first, 0.0);
    // Model 1 seen from somewhere looks like its fragment; model 3's view does not.
    // The first fragment is as near its source's view as the model it copies (2): a tie, which
    // goes to the lower index, the source.
    collection
        .set_views(vec![(1, object(2)), (3, object(1))])
        .unwrap();
    let after = collection.score(&ModeWeights::default(), None, &all, &all);
    assert_eq!(after.sets[0].source_first, 0.5);
    // A closed fragment is compared as a whole object, as the index compares it: no views.
    assert_eq!(before.sets[1].source_first, 0.0);
    assert_eq!(after.sets[1].source_first, 0.0);
    // The first other model is the same as before; whole objects do not see views.
    assert_eq!(after.sets[0].class_first, before.sets[0].class_first);
    assert_eq!(after.whole, before.whole);
    // A view of a model the collection does not have is refused.
    assert!(matches!(
        collection.set_views(vec![(4, object(0))]),
        Err(SearchError::Inconsistent(_))
    ));
}

#[test]
fn a_paired_gain_counts_the_changed_queries_and_their_error() {
    // Two right with the second only, one with the first only, one with both, one with neither:
    // differences 1, 1, −1, 0, 0, mean 0.2, sample variance 2.8 / 4.
    let gain = PairedGain::of([
        (false, true),
        (false, true),
        (true, false),
        (true, true),
        (false, false),
    ]);
    assert_eq!((gain.queries, gain.gained, gain.lost), (5, 2, 1));
    assert!((gain.gain - 0.2).abs() < 1e-12, "{}", gain.gain);
    let expected = (0.7f64 / 5.0).sqrt();
    assert!(
        (gain.standard_error - expected).abs() < 1e-12,
        "{}",
        gain.standard_error
    );
    // Nothing changed: no gain and no error; no queries: the same, not NaN.
    let same = PairedGain::of([(true, true), (false, false)]);
    assert_eq!((same.gain, same.standard_error), (0.0, 0.0));
    assert_eq!(PairedGain::of([]), PairedGain::default());
}

#[test]
fn cross_validation_holds_the_defaults_to_the_same_queries() {
    // Two classes of five (each model in its own fold), a set of copies and a set of copies
    // of other models.
    let models: Vec<Descriptors> = (0..10).map(object).collect();
    let sets = vec![
        FragmentSet {
            name: "copies".into(),
            fragments: (0..10).map(|i| (i, object(i))).collect(),
        },
        FragmentSet {
            name: "misplaced".into(),
            fragments: (0..10).map(|i| (i, object((i + 3) % 10))).collect(),
        },
    ];
    let classes = vec![0, 0, 0, 0, 0, 1, 1, 1, 1, 1];
    let mut collection = Collection::new(classes, models, sets).unwrap();
    let all: Vec<usize> = (0..10).collect();
    let defaults = collection.score(&ModeWeights::default(), None, &all, &all);
    let cv = cross_validate(&mut collection, 2);
    // Every query is held out once, so the defaults pooled over the folds are the defaults.
    for (pooled, whole) in cv.defaults_held_out.sets.iter().zip(&defaults.sets) {
        assert_eq!(pooled.fragments, whole.fragments);
        assert!((pooled.source_first - whole.source_first).abs() < 1e-12);
    }
    assert!((cv.defaults_held_out.whole.nn - defaults.whole.nn).abs() < 1e-12);
    // The paired gain is the difference of the pooled shares, fragment for fragment.
    let share = |row: &Row| {
        row.sets
            .iter()
            .map(|s| s.fragments as f64 * s.source_first)
            .sum::<f64>()
            / 20.0
    };
    let gain = &cv.source_first_gain;
    assert_eq!(gain.queries, 20);
    let expected = share(&cv.held_out) - share(&cv.defaults_held_out);
    assert!(
        (gain.gain - expected).abs() < 1e-12,
        "{} {expected}",
        gain.gain
    );
    assert_eq!(
        gain.gained as f64 - gain.lost as f64,
        (20.0 * gain.gain).round()
    );
    // The collection is left with the default weights' distances.
    assert_eq!(
        collection
            .score(&ModeWeights::default(), None, &all, &all)
            .sets[1]
            .source_first,
        defaults.sets[1].source_first
    );
}
