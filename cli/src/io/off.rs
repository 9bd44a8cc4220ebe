//! The OFF reader (by hand): `[ST][C][N][4][n]OFF` and `#` comments.

use glam::DVec3;

use super::{MeshFile, ParseFault, fault, fault_anywhere, parse_f64, push_fan};

pub(super) fn parse_off(text: &str) -> Result<MeshFile, ParseFault> {
    // Content lines: comments removed, blank lines skipped, 1-based numbers kept.
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let content = l.split('#').next().unwrap_or("").trim();
        (!content.is_empty()).then_some((i + 1, content))
    });
    let Some((header_line, header)) = lines.next() else {
        return fault_anywhere("the file is empty");
    };
    let mut head: Vec<&str> = header.split_ascii_whitespace().collect();
    let keyword = head[0];
    let (mut colours, mut normals, mut texture, mut homogeneous, mut dimension) =
        (false, false, false, false, false);
    if let Some(prefix) = keyword.strip_suffix("OFF") {
        // [ST][C][N][4][n]OFF
        let mut rest = prefix;
        for (flag, tag) in [
            (&mut texture, "ST"),
            (&mut colours, "C"),
            (&mut normals, "N"),
            (&mut homogeneous, "4"),
            (&mut dimension, "n"),
        ] {
            if let Some(r) = rest.strip_prefix(tag) {
                *flag = true;
                rest = r;
            }
        }
        if !rest.is_empty() {
            return fault(
                header_line,
                format!("unknown OFF keyword {keyword:?} (expected [ST][C][N][4][n]OFF)"),
            );
        }
        head.remove(0);
        if head
            .first()
            .is_some_and(|t| t.eq_ignore_ascii_case("BINARY"))
        {
            return fault(
                header_line,
                "binary OFF is not supported; convert the file to ASCII OFF, PLY or OBJ",
            );
        }
    } else if parse_f64(keyword).is_none() {
        return fault(
            header_line,
            format!("not an OFF file: the first line starts with {keyword:?} instead of OFF"),
        );
    }
    let _ = (colours, normals, texture); // skipped: only the leading coordinates are read
    // The header numbers: [dimension] NV NF [NE], on the keyword line or the next ones.
    let mut numbers: Vec<(usize, &str)> = head.iter().map(|t| (header_line, *t)).collect();
    let needed = if dimension { 3 } else { 2 };
    let mut count_line = header_line;
    while numbers.len() < needed {
        let Some((line_no, content)) = lines.next() else {
            return fault(
                count_line,
                "the file ends before the vertex and face counts",
            );
        };
        count_line = line_no;
        numbers.extend(content.split_ascii_whitespace().map(|t| (line_no, t)));
    }
    let mut next_count = |what: &str| -> Result<usize, ParseFault> {
        let (line_no, t) = numbers.remove(0);
        t.parse::<usize>().map_err(|_| ParseFault {
            line: Some(line_no),
            message: format!("the {what} {t:?} is not a non-negative integer"),
        })
    };
    let dim = if dimension {
        next_count("dimension")?
    } else {
        3
    };
    if dim != 3 {
        return fault(
            count_line,
            format!("the vertices have dimension {dim}; only 3 is supported"),
        );
    }
    let nv = next_count("vertex count")?;
    let nf = next_count("face count")?;
    let coords = if homogeneous { 4 } else { 3 };

    // Every vertex and every face takes a line of its own: refuse at once a
    // header that announces more than the file holds, before allocating
    // (with the message the reading would end with).
    let (remaining, end_line) = lines
        .clone()
        .fold((0usize, count_line), |(n, _), (l, _)| (n + 1, l));
    if nv > remaining {
        return fault(
            end_line,
            format!("the header announces {nv} vertices but the file ends after {remaining}"),
        );
    }
    if nf > remaining - nv {
        return fault(
            end_line,
            format!(
                "the header announces {nf} faces but the file ends after {}",
                remaining - nv
            ),
        );
    }
    let mut positions = Vec::with_capacity(nv);
    let mut last_line = count_line;
    for v in 0..nv {
        let Some((line_no, content)) = lines.next() else {
            return fault(
                last_line,
                format!("the header announces {nv} vertices but the file ends after {v}"),
            );
        };
        last_line = line_no;
        let mut c = [0.0f64; 4];
        let mut tokens = content.split_ascii_whitespace();
        for (k, c) in c.iter_mut().enumerate().take(coords) {
            let axis = ["x", "y", "z", "w"][k];
            let Some(t) = tokens.next() else {
                return fault(line_no, format!("vertex {v} has no {axis} coordinate"));
            };
            *c = parse_f64(t).ok_or_else(|| ParseFault {
                line: Some(line_no),
                message: format!("vertex {v}: the {axis} coordinate {t:?} is not a number"),
            })?;
        }
        let mut p = DVec3::new(c[0], c[1], c[2]);
        if homogeneous {
            if c[3] == 0.0 {
                return fault(line_no, format!("vertex {v} has the homogeneous weight 0"));
            }
            p /= c[3];
        }
        positions.push(p);
    }
    let mut triangles = Vec::with_capacity(nf);
    let mut polygons = 0;
    let mut corners: Vec<u32> = Vec::new();
    for f in 0..nf {
        let Some((line_no, content)) = lines.next() else {
            return fault(
                last_line,
                format!("the header announces {nf} faces but the file ends after {f}"),
            );
        };
        last_line = line_no;
        let mut tokens = content.split_ascii_whitespace();
        let t = tokens.next().unwrap_or("");
        let Ok(n) = t.parse::<usize>() else {
            return fault(
                line_no,
                format!("face {f}: the corner count {t:?} is not a non-negative integer"),
            );
        };
        if n < 3 {
            return fault(
                line_no,
                format!("face {f} has {n} corners; a face needs at least 3"),
            );
        }
        corners.clear();
        for k in 0..n {
            let Some(t) = tokens.next() else {
                return fault(
                    line_no,
                    format!("face {f} announces {n} corners but lists {k}"),
                );
            };
            match t.parse::<usize>() {
                Ok(i) if i < nv => corners.push(i as u32),
                Ok(i) => {
                    return fault(
                        line_no,
                        format!("face {f} uses vertex {i} but there are {nv} vertices"),
                    );
                }
                Err(_) => {
                    return fault(
                        line_no,
                        format!("face {f}: the vertex index {t:?} is not a non-negative integer"),
                    );
                }
            }
        }
        // Anything after the indices is a face colour: skipped.
        if n > 3 {
            polygons += 1;
        }
        push_fan(&mut triangles, &corners);
    }
    Ok(MeshFile {
        positions,
        triangles,
        kind: keyword_kind(keyword),
        welded: 0,
        polygons,
    })
}

fn keyword_kind(keyword: &str) -> String {
    if keyword.ends_with("OFF") {
        keyword.to_string()
    } else {
        "OFF (no keyword)".to_string()
    }
}
