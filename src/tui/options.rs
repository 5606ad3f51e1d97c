//! The console's start-up options beside the session itself: theme, keys, mode and pace.

use super::keymap::KeyMap;
use super::theme::Theme;
use crate::sim::projection::Orthographic;

/// Who sees what: in study mode a seat sees only its own turns and the statements
/// addressed to it; in demo mode everything is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Study,
    Demo,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Study => "study",
            Mode::Demo => "demo",
        }
    }
}

/// Pace steps for simulated seats, in milliseconds per round.
pub const PACES: [u64; 7] = [0, 100, 250, 500, 1000, 2000, 4000];

/// Start-up choices beside the session itself.
#[derive(Debug, Clone)]
pub struct AppOptions {
    pub theme: Theme,
    pub theme_index: Option<usize>,
    pub no_color: bool,
    pub keymap: KeyMap,
    pub mode: Mode,
    /// Index into [`PACES`].
    pub pace: usize,
    pub paused: bool,
    /// The projector layout: bigger markers, fewer and bigger labels.
    pub big: bool,
    /// `tomteach demo`: every seat simulated, a narration line, keys for the condition and
    /// a new seed.
    pub demo: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            theme: Theme::built_in("default").expect("built in"),
            theme_index: Some(0),
            no_color: false,
            keymap: KeyMap::default(),
            mode: Mode::Demo,
            pace: 3,
            paused: false,
            big: false,
            demo: false,
        }
    }
}

/// What the belief map is drawn on (see [`crate::sim::projection`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapPlane {
    /// The sphere itself, seen orthographically (d = 3 only).
    Sphere,
    /// The plane of `x*` and the learner's mean.
    TargetMean,
    /// The PCA plane of the beliefs shown.
    Pca,
}

impl MapPlane {
    /// The next plane at dimension `d` (the sphere view only at d = 3).
    pub fn next(self, d: usize) -> MapPlane {
        match self {
            MapPlane::Sphere => MapPlane::TargetMean,
            MapPlane::TargetMean => MapPlane::Pca,
            MapPlane::Pca if d == 3 => MapPlane::Sphere,
            MapPlane::Pca => MapPlane::TargetMean,
        }
    }
}

/// One step of the sphere view's rotation, radians (15°).
pub const MAP_TURN: f64 = std::f64::consts::PI / 12.0;

/// How the belief map is shown: its plane and the sphere view's rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSettings {
    pub plane: MapPlane,
    pub sphere: Orthographic,
}

impl MapSettings {
    /// The sphere view at d = 3, else the plane of `x*` and the learner's mean. The sphere
    /// is seen from 20° beside and 15° above `facing` (in demo mode, `x*`, so the learner's
    /// belief comes into view as it gathers there), else from yaw 30°, pitch 20°.
    pub fn for_dim(d: usize, facing: Option<&[f64]>) -> MapSettings {
        let sphere = match facing {
            Some(w) if d == 3 => {
                Orthographic::facing(w).turned(20f64.to_radians(), 15f64.to_radians())
            }
            _ => Orthographic {
                yaw: 30f64.to_radians(),
                pitch: 20f64.to_radians(),
            },
        };
        MapSettings {
            plane: if d == 3 {
                MapPlane::Sphere
            } else {
                MapPlane::TargetMean
            },
            sphere,
        }
    }
}
