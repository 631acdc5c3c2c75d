//! Gmsh MSH 4.1 ASCII input of hexahedral meshes (format: Gmsh reference manual §10.1
//! "MSH file format", version 4.1).
//!
//! Read sections: `$MeshFormat` (must be `4.1 0 …`, ASCII), `$PhysicalNames`, `$Entities`
//! (physical tags of points, curves, surfaces, volumes), `$Nodes`, `$Elements`; other sections
//! are skipped. Elements:
//! - type 5 (8-node hexahedron, node order = VTK order) → cells; material id = the first
//!   physical tag of the cell's volume entity (0 if it has none);
//! - type 3 (4-node quadrangle) on a surface entity with physical tags → tagged boundary faces,
//!   matched to hexahedron faces by their node set (one [`BoundaryFace`] per physical tag);
//!   a quad that is no face of a hexahedron, or lies between two hexahedra, is an error;
//! - types 15 (point) and 1 (2-node line) are ignored (lower-dimensional entities);
//! - anything else is an error naming the type.
//!
//! Boundary tag names come from `$PhysicalNames` (dimension 2), or `physical_<tag>` when a
//! surface group has no name; tag ids follow increasing physical tag numbers. Errors name the
//! file, the section and the line.

use super::hex_mesh::{BoundaryFace, HexMesh};
use crate::error::{Error, Result};
use crate::fe::q1;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, section: &str, line: usize, message: impl Into<String>) -> Error {
        Error::Input {
            file: PathBuf::from(self.file),
            location: format!("section {section}, line {line}"),
            message: message.into(),
        }
    }
}

/// A section: name, line of `$Name`, numbered body lines, line of `$EndName`.
type Section<'a> = (&'a str, usize, Vec<(usize, &'a str)>, usize);

/// Whitespace tokens of a section with their (1-based) line numbers.
struct Tokens<'a> {
    toks: Vec<(&'a str, usize)>,
    pos: usize,
    section: &'a str,
    end_line: usize,
}

impl<'a> Tokens<'a> {
    fn new(lines: &[(usize, &'a str)], section: &'a str, end_line: usize) -> Self {
        let toks = lines
            .iter()
            .flat_map(|&(n, l)| l.split_whitespace().map(move |t| (t, n)))
            .collect();
        Tokens {
            toks,
            pos: 0,
            section,
            end_line,
        }
    }
    fn remaining(&self) -> usize {
        self.toks.len() - self.pos
    }
    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .map(|t| t.1)
            .unwrap_or(self.end_line)
    }
    fn next<T: std::str::FromStr>(&mut self, ctx: &Ctx, what: &str) -> Result<T> {
        let (tok, line) = *self.toks.get(self.pos).ok_or_else(|| {
            ctx.err(
                self.section,
                self.end_line,
                format!("unexpected end of section, expected {what}"),
            )
        })?;
        self.pos += 1;
        tok.parse::<T>().map_err(|_| {
            ctx.err(
                self.section,
                line,
                format!("expected {what}, found '{tok}'"),
            )
        })
    }
    fn finish(&self, ctx: &Ctx) -> Result<()> {
        match self.toks.get(self.pos) {
            None => Ok(()),
            Some(&(t, l)) => Err(ctx.err(self.section, l, format!("unexpected extra data '{t}'"))),
        }
    }
}

/// Read a hexahedral mesh from a Gmsh MSH 4.1 ASCII file (module docs). The result is
/// validated ([`HexMesh::validate`]); an inverted hexahedron is reported with its element tag.
pub fn read_msh(path: &Path) -> Result<HexMesh> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_msh(path, &text)
}

/// Parse MSH 4.1 ASCII text; `path` is used in error messages only.
pub fn parse_msh(path: &Path, text: &str) -> Result<HexMesh> {
    let ctx = Ctx { file: path };
    // --- Split into sections: name → (start line, lines inside).
    let mut sections: Vec<Section> = Vec::new();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    while let Some((n, l)) = lines.next() {
        if l.is_empty() {
            continue;
        }
        let Some(name) = l.strip_prefix('$') else {
            return Err(ctx.err(
                "(top level)",
                n,
                format!("expected a section start '$Name', found '{l}'"),
            ));
        };
        let end = format!("$End{name}");
        let mut body = Vec::new();
        let mut end_line = None;
        for (m, x) in lines.by_ref() {
            if x == end {
                end_line = Some(m);
                break;
            }
            body.push((m, x));
        }
        let end_line =
            end_line.ok_or_else(|| ctx.err(&format!("${name}"), n, format!("missing {end}")))?;
        sections.push((name, n, body, end_line));
    }
    let find = |name: &str| sections.iter().find(|s| s.0 == name);

    // --- $MeshFormat
    let (_, n0, body, end) = find("MeshFormat")
        .ok_or_else(|| ctx.err("$MeshFormat", 1, "missing $MeshFormat section"))?;
    let mut t = Tokens::new(body, "$MeshFormat", *end);
    let version: String = t.next(&ctx, "the format version")?;
    let file_type: i64 = t.next(&ctx, "the file type (0 = ASCII)")?;
    if version != "4.1" {
        return Err(ctx.err(
            "$MeshFormat",
            n0 + 1,
            format!("version {version} not supported (expected 4.1)"),
        ));
    }
    if file_type != 0 {
        return Err(ctx.err(
            "$MeshFormat",
            n0 + 1,
            "binary MSH not supported (expected ASCII, file type 0)",
        ));
    }

    // --- $PhysicalNames: (dim, tag) → name
    let mut names: HashMap<(i32, i32), String> = HashMap::new();
    if let Some((_, _, body, end)) = find("PhysicalNames") {
        let mut it = body.iter().filter(|(_, l)| !l.is_empty());
        let &(n1, first) = it
            .next()
            .ok_or_else(|| ctx.err("$PhysicalNames", *end, "missing the number of names"))?;
        let count: usize = first.parse().map_err(|_| {
            ctx.err(
                "$PhysicalNames",
                n1,
                format!("expected the number of names, found '{first}'"),
            )
        })?;
        let mut read = 0;
        for &(n, l) in it {
            let bad = || {
                ctx.err(
                    "$PhysicalNames",
                    n,
                    format!("expected 'dimension tag \"name\"', found '{l}'"),
                )
            };
            let mut parts = l.splitn(3, char::is_whitespace);
            let dim: i32 = parts.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
            let tag: i32 = parts
                .next()
                .and_then(|s| s.trim().parse().ok())
                .ok_or_else(bad)?;
            let rest = parts.next().ok_or_else(bad)?.trim();
            let name = rest
                .strip_prefix('"')
                .and_then(|s| s.strip_suffix('"'))
                .ok_or_else(bad)?;
            names.insert((dim, tag), name.to_string());
            read += 1;
        }
        if read != count {
            return Err(ctx.err(
                "$PhysicalNames",
                *end,
                format!("{count} names announced, {read} found"),
            ));
        }
    }

    // --- $Entities: (dim, entity tag) → physical tags
    let mut entity_phys: HashMap<(i32, i32), Vec<i32>> = HashMap::new();
    if let Some((_, _, body, end)) = find("Entities") {
        let mut t = Tokens::new(body, "$Entities", *end);
        let mut counts = [0usize; 4];
        for c in counts.iter_mut() {
            *c = t.next(&ctx, "an entity count")?;
        }
        for (dim, &count) in counts.iter().enumerate() {
            for _ in 0..count {
                let tag: i32 = t.next(&ctx, "an entity tag")?;
                let n_coords = if dim == 0 { 3 } else { 6 };
                for _ in 0..n_coords {
                    t.next::<f64>(&ctx, "an entity coordinate")?;
                }
                let np: usize = t.next(&ctx, "the number of physical tags")?;
                let mut phys = Vec::with_capacity(np.min(t.remaining()));
                for _ in 0..np {
                    phys.push(t.next::<i32>(&ctx, "a physical tag")?);
                }
                if dim > 0 {
                    let nb: usize = t.next(&ctx, "the number of bounding entities")?;
                    for _ in 0..nb {
                        t.next::<i32>(&ctx, "a bounding entity tag")?;
                    }
                }
                entity_phys.insert((dim as i32, tag), phys);
            }
        }
        t.finish(&ctx)?;
    }

    // --- $Nodes
    let (_, _, body, end) =
        find("Nodes").ok_or_else(|| ctx.err("$Nodes", 1, "missing $Nodes section"))?;
    let mut t = Tokens::new(body, "$Nodes", *end);
    let n_blocks: usize = t.next(&ctx, "the number of entity blocks")?;
    let n_nodes: usize = t.next(&ctx, "the number of nodes")?;
    t.next::<u64>(&ctx, "the minimum node tag")?;
    t.next::<u64>(&ctx, "the maximum node tag")?;
    let mut node_index: HashMap<u64, usize> = HashMap::with_capacity(n_nodes.min(t.remaining()));
    let mut vertices: Vec<[f64; 3]> = Vec::with_capacity(n_nodes.min(t.remaining()));
    for _ in 0..n_blocks {
        let dim: i32 = t.next(&ctx, "an entity dimension")?;
        t.next::<i32>(&ctx, "an entity tag")?;
        let parametric: i32 = t.next(&ctx, "the parametric flag")?;
        let count: usize = t.next(&ctx, "the number of nodes in the block")?;
        let mut tags = Vec::with_capacity(count.min(t.remaining()));
        for _ in 0..count {
            let line = t.line();
            let tag: u64 = t.next(&ctx, "a node tag")?;
            if node_index
                .insert(tag, vertices.len() + tags.len())
                .is_some()
            {
                return Err(ctx.err("$Nodes", line, format!("node tag {tag} appears twice")));
            }
            tags.push(tag);
        }
        let extra = if parametric != 0 {
            dim.max(0) as usize
        } else {
            0
        };
        for _ in 0..count {
            let line = t.line();
            let mut x = [0.0f64; 3];
            for v in x.iter_mut() {
                *v = t.next(&ctx, "a node coordinate")?;
            }
            if !x.iter().all(|v| v.is_finite()) {
                return Err(ctx.err("$Nodes", line, "non-finite node coordinate"));
            }
            for _ in 0..extra {
                t.next::<f64>(&ctx, "a parametric coordinate")?;
            }
            vertices.push(x);
        }
    }
    t.finish(&ctx)?;
    if vertices.len() != n_nodes {
        return Err(ctx.err(
            "$Nodes",
            *end,
            format!("{n_nodes} nodes announced, {} found", vertices.len()),
        ));
    }

    // --- $Elements
    let (_, _, body, end) =
        find("Elements").ok_or_else(|| ctx.err("$Elements", 1, "missing $Elements section"))?;
    let mut t = Tokens::new(body, "$Elements", *end);
    let n_blocks: usize = t.next(&ctx, "the number of entity blocks")?;
    t.next::<usize>(&ctx, "the number of elements")?;
    t.next::<u64>(&ctx, "the minimum element tag")?;
    t.next::<u64>(&ctx, "the maximum element tag")?;
    let mut cells: Vec<[usize; 8]> = Vec::new();
    let mut cell_info: Vec<(u64, usize)> = Vec::new(); // element tag, line
    let mut material: Vec<u32> = Vec::new();
    let mut quads: Vec<([usize; 4], i32, usize)> = Vec::new(); // nodes, surface entity, line
    let node = |t: &mut Tokens, ctx: &Ctx| -> Result<usize> {
        let line = t.line();
        let tag: u64 = t.next(ctx, "a node tag")?;
        node_index.get(&tag).copied().ok_or_else(|| {
            ctx.err(
                "$Elements",
                line,
                format!("element refers to unknown node {tag}"),
            )
        })
    };
    for _ in 0..n_blocks {
        let line = t.line();
        let dim: i32 = t.next(&ctx, "an entity dimension")?;
        let entity: i32 = t.next(&ctx, "an entity tag")?;
        let etype: i32 = t.next(&ctx, "an element type")?;
        let count: usize = t.next(&ctx, "the number of elements in the block")?;
        let n_per = match etype {
            5 => 8,
            3 => 4,
            1 => 2,
            15 => 1,
            other => {
                return Err(ctx.err(
                    "$Elements",
                    line,
                    format!(
                        "element type {other} not supported (expected 5 = hexahedron, 3 = \
                         quadrangle; 1 = line and 15 = point are ignored)"
                    ),
                ))
            }
        };
        let mat = entity_phys
            .get(&(3, entity))
            .and_then(|p| p.first())
            .map(|&p| p.max(0) as u32)
            .unwrap_or(0);
        for _ in 0..count {
            let eline = t.line();
            let etag: u64 = t.next(&ctx, "an element tag")?;
            let mut ids = [0usize; 8];
            for id in ids.iter_mut().take(n_per) {
                *id = node(&mut t, &ctx)?;
            }
            match etype {
                5 => {
                    if dim != 3 {
                        return Err(ctx.err(
                            "$Elements",
                            line,
                            format!("hexahedra on an entity of dimension {dim}"),
                        ));
                    }
                    cells.push(ids);
                    cell_info.push((etag, eline));
                    material.push(mat);
                }
                3 => quads.push(([ids[0], ids[1], ids[2], ids[3]], entity, eline)),
                _ => {}
            }
        }
    }
    t.finish(&ctx)?;
    if cells.is_empty() {
        return Err(ctx.err(
            "$Elements",
            *end,
            "no hexahedra (element type 5) in the file",
        ));
    }
    for (c, cell) in cells.iter().enumerate() {
        let x: [[f64; 3]; 8] = std::array::from_fn(|k| vertices[cell[k]]);
        let det = q1::min_corner_det_j(&x);
        if det.is_nan() || det <= 0.0 {
            let (etag, eline) = cell_info[c];
            return Err(ctx.err(
                "$Elements",
                eline,
                format!("hexahedron {etag} is inverted or degenerate (min det J = {det:e})"),
            ));
        }
    }

    // --- Boundary tags: dim-2 physical groups, in increasing tag order.
    let mut groups: BTreeMap<i32, String> = BTreeMap::new();
    for (&(dim, tag), name) in &names {
        if dim == 2 {
            groups.insert(tag, name.clone());
        }
    }
    for (&(dim, _), phys) in &entity_phys {
        if dim == 2 {
            for &p in phys {
                groups.entry(p).or_insert_with(|| format!("physical_{p}"));
            }
        }
    }
    let tag_of: HashMap<i32, u32> = groups
        .keys()
        .enumerate()
        .map(|(i, &p)| (p, i as u32))
        .collect();
    let tag_names: Vec<String> = groups.into_values().collect();

    let mut faces: HashMap<[usize; 4], (usize, u8, u8)> = HashMap::new(); // cell, face, count
    for (c, cell) in cells.iter().enumerate() {
        for f in 0..6 {
            let mut k = q1::FACE_VERTICES[f].map(|i| cell[i]);
            k.sort_unstable();
            faces
                .entry(k)
                .and_modify(|e| e.2 += 1)
                .or_insert((c, f as u8, 1));
        }
    }
    let mut boundary_faces = Vec::new();
    for (nodes, entity, line) in quads {
        let Some(phys) = entity_phys.get(&(2, entity)).filter(|p| !p.is_empty()) else {
            continue; // untagged surface
        };
        let mut k = nodes;
        k.sort_unstable();
        let &(cell, local_face, count) = faces.get(&k).ok_or_else(|| {
            ctx.err(
                "$Elements",
                line,
                "quadrangle is not a face of any hexahedron",
            )
        })?;
        if count > 1 {
            return Err(ctx.err(
                "$Elements",
                line,
                "quadrangle lies between two hexahedra (only boundary faces can be tagged)",
            ));
        }
        for p in phys {
            boundary_faces.push(BoundaryFace {
                cell,
                local_face,
                tag: tag_of[p],
            });
        }
    }
    let mut mesh = HexMesh {
        vertices,
        cells,
        material,
        boundary_faces,
        tag_names,
    };
    mesh.remove_unused_vertices();
    mesh.validate()?;
    Ok(mesh)
}
