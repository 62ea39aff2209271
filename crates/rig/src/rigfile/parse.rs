//! [`RigFile::parse`] and [`RigFile::load`]: the TOML read into its raw shape, the section
//! counts checked before anything else, then joints, chains and DH rows checked in file
//! order.

use super::check::Ctx;
use super::location::LineIndex;
use super::raw::RawRigFile;
use super::{
    Location, MAX_CHAINS, MAX_DH_ROWS, MAX_JOINTS, RigChain, RigFile, RigFileError, RigFileProblem,
    RigJoint, is_known_solver,
};
use crate::dh::{DhChain, DhRow};
use std::path::Path;
use toml::Spanned;

impl RigFile {
    /// Parses and checks a rig file. `path` is only used in messages.
    ///
    /// # Errors
    /// Bad TOML, unknown keys, wrong types, non-finite numbers, zero or parallel axes,
    /// `min > max`, values out of range, an unknown `solver`, more entries or longer names
    /// than [the limits](super#limits); each with the line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RigFileError> {
        let ctx = Ctx {
            lines: LineIndex::new(text),
            path,
        };
        let raw: RawRigFile = toml::from_str(text).map_err(|e| RigFileError {
            path: path.to_path_buf(),
            location: Location::of_offset(text, e.span().map_or(0, |s| s.start)),
            problem: RigFileProblem::Toml {
                message: e.message().trim().to_owned(),
            },
        })?;

        // Counts first, so nothing below works on more than the limits.
        ctx.count(
            "`[joints]` entries",
            raw.joints.keys().map(Spanned::span),
            MAX_JOINTS,
        )?;
        ctx.count(
            "`[chains]` entries",
            raw.chains.keys().map(Spanned::span),
            MAX_CHAINS,
        )?;
        ctx.count(
            "`[[dh]]` rows",
            raw.dh.iter().map(Spanned::span),
            MAX_DH_ROWS,
        )?;

        // The maps are sorted by name; errors and entries go in file order.
        let mut raw_joints: Vec<_> = raw.joints.iter().collect();
        raw_joints.sort_by_key(|(name, _)| name.span().start);
        let mut joints = Vec::with_capacity(raw_joints.len());
        for (name, joint) in raw_joints {
            joints.push(RigJoint {
                name: ctx.name("a joint name", name)?,
                kind: joint.get_ref().to_kind(&ctx)?,
                location: ctx.loc(name.span()),
            });
        }

        let mut raw_chains: Vec<_> = raw.chains.iter().collect();
        raw_chains.sort_by_key(|(name, _)| name.span().start);
        let mut chains = Vec::with_capacity(raw_chains.len());
        for (name, chain) in raw_chains {
            let c = chain.get_ref();
            let solver = match &c.solver {
                Some(s) => {
                    let solver = ctx.name("`solver`", s)?;
                    if !is_known_solver(&solver) {
                        return Err(ctx.at(s.span(), RigFileProblem::UnknownSolver { solver }));
                    }
                    Some(solver)
                }
                None => None,
            };
            chains.push(RigChain {
                name: ctx.name("a chain name", name)?,
                root: ctx.name("`root`", &c.root)?,
                effector: ctx.name("`effector`", &c.effector)?,
                solver,
                location: ctx.loc(name.span()),
                root_location: ctx.loc(c.root.span()),
                effector_location: ctx.loc(c.effector.span()),
            });
        }

        let mut rows = Vec::with_capacity(raw.dh.len());
        let mut dh_locations = Vec::with_capacity(raw.dh.len());
        for (i, row) in raw.dh.iter().enumerate() {
            let r = row.get_ref().to_row(i, &ctx)?;
            let taken = r.name == "base"
                || r.name == "effector"
                || rows.iter().any(|o: &DhRow| o.name == r.name);
            if taken {
                let span = row
                    .get_ref()
                    .name
                    .as_ref()
                    .map_or(row.span(), Spanned::span);
                return Err(ctx.at(span, RigFileProblem::DuplicateDhName { name: r.name }));
            }
            rows.push(r);
            dh_locations.push(ctx.loc(row.span()));
        }
        let dh = (!rows.is_empty()).then_some(DhChain { rows });

        Ok(Self {
            path: path.to_path_buf(),
            joints,
            chains,
            dh,
            dh_locations,
        })
    }

    /// Reads and parses a rig file from disk: a regular file of at most
    /// [`puppetry_io::MAX_RIG_FILE`] bytes (a FIFO or `/dev/zero` is refused unread).
    ///
    /// # Errors
    /// The file cannot be read (reported at line 1), or any error of [`RigFile::parse`].
    pub fn load(path: &Path) -> Result<Self, RigFileError> {
        let text =
            puppetry_io::read_limited_string(path, puppetry_io::MAX_RIG_FILE).map_err(|e| {
                RigFileError {
                    path: path.to_path_buf(),
                    location: Location { line: 1, column: 1 },
                    problem: RigFileProblem::Toml {
                        message: format!("cannot read the file: {e}"),
                    },
                }
            })?;
        Self::parse(&text, path)
    }
}
