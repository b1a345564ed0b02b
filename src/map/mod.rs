//! The photon map: photons stored where light hit surfaces, each with its
//! position, optical path length s (scene units; time = s / c), RGBE flux,
//! packed normal, source index and bounce count — 28 bytes per photon, so
//! 10 M photons take 280 MB in memory and on disk.
//!
//! - [`photon`]: the 28-byte [`Photon`] record.
//! - [`kdtree`]: [`PhotonTree`], a pointer-free balanced 4D kd-tree on
//!   [x, y, z, s] whose nodes are the photons themselves, with kNN, radius and
//!   path-length-window queries that do not allocate; spatial-only queries
//!   use a 3D [`SpatialIndex`] (16 bytes in memory per indexed photon),
//!   whose part of the indirect photons the file stores (4 bytes each) and
//!   the others are built on first use.
//! - [`estimate`]: density estimators with physical units.
//! - [`walls`]: walls across a lookup's disc, found by short rays, whose
//!   far side's photons are not counted.
//! - [`window`]: single-time estimates (density, step, pulse) by a 3D
//!   neighbourhood weighted by a window in time.
//! - [`file`]: the `.tpm` file (header + photons in tree order + block
//!   CRCs + the indirect photons' 3D index), written atomically and loaded
//!   by memory-mapping.
//! - [`external`]: the build out of core (`mkpmap --mem`): photons traced
//!   in parts into the output, split in place by external medians, blocks built in memory.
//! - [`paged`]: such a map queried in place, each block verified on first touch.
//! - [`merge`]: shards of a map (`mkpmap --shard K/N`) joined into the map
//!   one process would have written.

pub mod build;
pub mod estimate;
pub mod file;
pub mod kdtree;
pub mod external;
pub mod merge;
pub mod paged;
pub mod walls;
pub mod window;

pub use file::{load_tpm, write_tpm, MappedPhotons, PhotonMap, PmapError, SourceInfo, TpmHeader};
pub use kdtree::{Budget, Metric, Neighbours, PhotonTree, SpatialIndex};
pub use crate::base::photon::{Photon, PHOTON_SIZE};
