//! The real meshes of ../shared/meshes (beside the repository): every valid
//! one is accepted by `Mesh::new`, every invalid one refused with the status
//! that /work/shared/meshes/README.md implies. Skips with a message when the
//! folder is absent.

mod common;

use spherize::{Mesh, Status, ValidateOptions};
use spherize_cli::io::{ReadOptions, read_mesh};

#[test]
fn valid_meshes_are_accepted() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    // (file, vertices, faces) from the README's table.
    let table = [
        ("dino.off", 3916, 7828),
        ("cheburashka.obj", 6669, 13334),
        ("fandisk.obj", 6475, 12946),
        ("homer.obj", 6002, 12000),
        ("spot.obj", 2930, 5856),
        ("nefertiti.obj", 49971, 99938),
        ("cactus.off", 620, 1236),
        ("blobby.off", 2027, 4050),
    ];
    for (file, v, f) in table {
        let m = read_mesh(&dir.join("valid").join(file), &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (m.positions.len(), m.triangles.len()),
            (v, f),
            "{file}: vertex and face counts"
        );
        if let Err(e) = Mesh::new(m.positions, m.triangles, &ValidateOptions::default()) {
            panic!("{file} is refused: {e}");
        }
    }
}

#[test]
fn invalid_meshes_are_refused_with_their_status() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    let table = [
        ("cow-pinched-vertex.obj", Status::NonManifoldVertex),
        ("rocker-arm-genus1.obj", Status::GenusNotZero),
        ("stanford-bunny-holes.obj", Status::OpenBoundary),
        // 468 of its 500 faces are quads. As polygons it has no non-manifold
        // edge; split into fans from the first corner (as this reader, tobj
        // and most tools do), quads at lines 1170 and 1171, which share the
        // edges 71-139 and 139-138, give the same triangle (71, 139, 138)
        // in opposite orders (a fold) and put their common diagonal 71-139 in 4
        // triangles: the README's "one non-manifold edge". `Mesh::new` refuses
        // only same-order repeats as duplicates, so the status is NonManifoldEdge.
        ("suzanne-open-nonmanifold.obj", Status::NonManifoldEdge),
        ("teapot-open-4-parts.obj", Status::OpenBoundary),
    ];
    // Every invalid mesh needs an expected status here.
    let mut present: Vec<String> = std::fs::read_dir(dir.join("invalid"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    present.sort();
    let mut listed: Vec<String> = table.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(
        present, listed,
        "every invalid mesh needs an expected status here"
    );
    for (file, status) in table {
        let m = read_mesh(&dir.join("invalid").join(file), &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        match Mesh::new(m.positions, m.triangles, &ValidateOptions::default()) {
            Ok(_) => panic!("{file} is accepted"),
            Err(e) => assert_eq!(e.status, status, "{file}: {e}"),
        }
    }
}

#[test]
fn suzanne_is_refused_for_the_triangles_its_folded_quads_give() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    let m = read_mesh(
        &dir.join("invalid/suzanne-open-nonmanifold.obj"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(m.polygons, 468);
    let (t269, t270) = (m.triangles[269], m.triangles[270]);
    assert_eq!((t269, t270), ([70, 138, 137], [70, 137, 138]));
    let e = Mesh::new(m.positions, m.triangles, &ValidateOptions::default()).unwrap_err();
    assert!(
        e.message.ends_with(
            "faces 269 and 270 use the same three vertices in opposite orders (the surface folds back on itself)"
        ),
        "{e}"
    );
}

#[test]
fn the_rocker_arm_has_genus_1() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    let m = read_mesh(
        &dir.join("invalid/rocker-arm-genus1.obj"),
        &ReadOptions::default(),
    )
    .unwrap();
    let e = Mesh::new(m.positions, m.triangles, &ValidateOptions::default()).unwrap_err();
    assert!(e.message.starts_with("genus is 1 ("), "{e}");
    assert!(e.message.contains(" = 0), only genus 0"), "{e}");
}

#[test]
fn the_bunny_has_223_boundary_edges() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    let m = read_mesh(
        &dir.join("invalid/stanford-bunny-holes.obj"),
        &ReadOptions::default(),
    )
    .unwrap();
    let e = Mesh::new(m.positions, m.triangles, &ValidateOptions::default()).unwrap_err();
    assert!(
        e.message
            .starts_with("the surface is open: 223 boundary edges"),
        "{e}"
    );
}
