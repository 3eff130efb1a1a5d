//! World files (`worlds/*.toml`): walls, boxes and teaching places, validated.
//!
//! See `worlds/office.toml` for a commented example of every key.

use super::geometry::{Obstacle, Rect};
use crate::config::{ConfigError, SourceFile};
use crate::math::Pose2;
use crate::speech::parse_romaji;
use serde::{Deserialize, Serialize};

/// Default wall thickness (m).
pub const DEFAULT_WALL_THICKNESS: f64 = 0.1;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    name: String,
    bounds: BoundsFile,
    start: Option<StartFile>,
    #[serde(default)]
    walls: Vec<WallFile>,
    #[serde(default)]
    boxes: Vec<BoxFile>,
    #[serde(default)]
    places: Vec<PlaceFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsFile {
    min: [f64; 2],
    max: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    position: [f64; 2],
    #[serde(default)]
    heading_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WallFile {
    id: Option<String>,
    #[serde(default = "present_by_default")]
    present: bool,
    from: [f64; 2],
    to: [f64; 2],
    #[serde(default = "default_thickness")]
    thickness: f64,
}

fn present_by_default() -> bool {
    true
}

fn default_thickness() -> f64 {
    DEFAULT_WALL_THICKNESS
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoxFile {
    id: Option<String>,
    #[serde(default = "present_by_default")]
    present: bool,
    center: [f64; 2],
    size: [f64; 2],
    #[serde(default)]
    angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaceFile {
    id: String,
    name: String,
    category: String,
    center: [f64; 2],
    size: [f64; 2],
}

/// A teaching place: where the robot stands when the person names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// Stable identifier, used by tours, renames and ground truth.
    pub id: String,
    /// The spoken name (syllable romaji) at the start of a session.
    pub name: String,
    /// Scene category; places of one category share an image-feature prototype.
    pub category: String,
    /// The rectangle the robot stands in when taught.
    pub rect: Rect,
}

/// A validated world.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The world's name.
    pub name: String,
    /// Everything lies inside these bounds.
    pub bounds: Rect,
    /// The robot's pose when a session starts.
    pub start: Pose2,
    /// Walls (first, in file order) and boxes, as solid oriented boxes; then the
    /// scenario's own walls and boxes, if it adds any.
    pub obstacles: Vec<Obstacle>,
    /// Per obstacle, its `id` (how a scenario's `[[change]]` refers to it).
    pub obstacle_ids: Vec<Option<String>>,
    /// Per obstacle, whether it stands when a session starts (`present = false`: only
    /// after a `[[change]]` adds it).
    pub present: Vec<bool>,
    /// Teaching places, in file order.
    pub places: Vec<Place>,
}

impl World {
    /// Parses and validates a world file.
    pub fn from_source(src: &SourceFile) -> Result<Self, ConfigError> {
        let file: WorldFile = src.parse()?;
        let bounds = Rect {
            min: file.bounds.min,
            max: file.bounds.max,
        };
        check_finite(src, "bounds.min", &file.bounds.min)?;
        check_finite(src, "bounds.max", &file.bounds.max)?;
        if bounds.min[0] >= bounds.max[0] || bounds.min[1] >= bounds.max[1] {
            return Err(src.error("bounds", "`min` must be below and left of `max`"));
        }
        for (field, corner) in [("bounds.min", bounds.min), ("bounds.max", bounds.max)] {
            for v in corner {
                let why = "metres from the origin: a building, not a country";
                src.check_within(field, v, (-MAX_COORDINATE, MAX_COORDINATE), false, why)?;
            }
        }
        let (width, height) = (bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1]);
        let area = width * height;
        if area > MAX_AREA {
            return Err(src.error(
                "bounds",
                format!(
                    "{width:.0} × {height:.0} m is {area:.1e} m²; at most {MAX_AREA:.1e} (0.25 km²: the ground-truth raster and every map grow with the area)"
                ),
            ));
        }
        let places = validate_places(src, &file.places, &bounds)?;
        let start = match &file.start {
            Some(s) => {
                check_finite(src, "start.position", &s.position)?;
                let why = "degrees";
                src.check_within(
                    "start.heading_deg",
                    s.heading_deg,
                    (-360.0, 360.0),
                    false,
                    why,
                )?;
                Pose2::new(s.position[0], s.position[1], s.heading_deg.to_radians())
            }
            None => {
                let [x, y] = places[0].rect.center();
                Pose2::new(x, y, 0.0)
            }
        };
        let mut world = World {
            name: file.name,
            bounds,
            start,
            obstacles: Vec::new(),
            obstacle_ids: Vec::new(),
            present: Vec::new(),
            places,
        };
        world.add_obstacles(src, &file.walls, &file.boxes)?;
        Ok(world)
    }

    /// Adds walls and boxes read from `src` (the world file, or a scenario that brings
    /// its own), checking them and that places and the start stay clear of them.
    pub(crate) fn add_obstacles(
        &mut self,
        src: &SourceFile,
        walls: &[WallFile],
        boxes: &[BoxFile],
    ) -> Result<(), ConfigError> {
        let add = |world: &mut World, field: &str, id: &Option<String>, present, o| {
            if let Some(id) = id {
                if id.trim().is_empty() {
                    return Err(src.error(&format!("{field}.id"), "must not be empty"));
                }
                if world.obstacle_ids.iter().flatten().any(|other| other == id) {
                    return Err(src.error(
                        &format!("{field}.id"),
                        format!("duplicate wall or box id `{id}`"),
                    ));
                }
            }
            world.obstacles.push(o);
            world.obstacle_ids.push(id.clone());
            world.present.push(present);
            Ok(())
        };
        for (i, w) in walls.iter().enumerate() {
            let field = format!("walls[{i}]");
            check_finite(src, &field, &[w.from[0], w.from[1], w.to[0], w.to[1]])?;
            src.check_positive(&format!("{field}.thickness"), w.thickness)?;
            if w.from == w.to {
                return Err(src.error(
                    &format!("{field}.to"),
                    "a wall needs distinct `from` and `to`",
                ));
            }
            for (key, end) in [("from", w.from), ("to", w.to)] {
                self.check_inside(src, &format!("{field}.{key}"), end)?;
            }
            let wall = Obstacle::wall(w.from, w.to, w.thickness);
            add(self, &field, &w.id, w.present, wall)?;
        }
        for (i, b) in boxes.iter().enumerate() {
            let field = format!("boxes[{i}]");
            check_finite(src, &format!("{field}.center"), &b.center)?;
            self.check_inside(src, &format!("{field}.center"), b.center)?;
            src.check_positive(&format!("{field}.size"), b.size[0].min(b.size[1]))?;
            check_finite(src, &format!("{field}.angle_deg"), &[b.angle_deg])?;
            let solid = Obstacle {
                center: b.center,
                half: [b.size[0] / 2.0, b.size[1] / 2.0],
                angle: b.angle_deg.to_radians(),
            };
            add(self, &field, &b.id, b.present, solid)?;
        }
        self.check_free_space(src)
    }

    /// Fails unless the point `p` of `field` lies inside the bounds.
    fn check_inside(&self, src: &SourceFile, field: &str, p: [f64; 2]) -> Result<(), ConfigError> {
        if self.bounds.contains(p) {
            return Ok(());
        }
        let [min, max] = [self.bounds.min, self.bounds.max];
        let message = format!("{p:?} lies outside the bounds {min:?} to {max:?}");
        Err(src.error(field, message))
    }

    /// Index of the wall or box with identifier `id`.
    pub fn obstacle_index(&self, id: &str) -> Option<usize> {
        self.obstacle_ids
            .iter()
            .position(|o| o.as_deref() == Some(id))
    }

    /// The place with identifier `id`.
    pub fn place(&self, id: &str) -> Option<&Place> {
        self.places.iter().find(|p| p.id == id)
    }

    /// Index of the place with identifier `id`.
    pub fn place_index(&self, id: &str) -> Option<usize> {
        self.places.iter().position(|p| p.id == id)
    }

    /// Place rectangles and the start must be clear of walls and boxes.
    fn check_free_space(&self, src: &SourceFile) -> Result<(), ConfigError> {
        for (i, p) in self.places.iter().enumerate() {
            if self.obstacles.iter().any(|o| o.overlaps_rect(&p.rect)) {
                return Err(src.error(
                    &format!("places[{i}]"),
                    format!("place `{}`: its rectangle overlaps a wall or box", p.id),
                ));
            }
        }
        let start = [self.start.x, self.start.y];
        let inside_obstacle = self
            .obstacles
            .iter()
            .any(|o| o.signed_distance(start) <= 0.0);
        if !self.bounds.contains(start) || inside_obstacle {
            return Err(src.error(
                "start.position",
                "the start lies outside the bounds or inside a wall or box",
            ));
        }
        Ok(())
    }
}

/// The farthest a world's bounds may lie from the origin (m).
pub const MAX_COORDINATE: f64 = 10_000.0;
/// The largest area a world's bounds may enclose (m²): 10⁸ cells of the 5 cm raster.
pub const MAX_AREA: f64 = 250_000.0;
/// The most syllables a place name may have.
pub const MAX_NAME_SYLLABLES: usize = 32;

fn validate_places(
    src: &SourceFile,
    files: &[PlaceFile],
    bounds: &Rect,
) -> Result<Vec<Place>, ConfigError> {
    if files.is_empty() {
        return Err(src.error("places", "a world needs at least one `[[places]]` entry"));
    }
    let mut places: Vec<Place> = Vec::with_capacity(files.len());
    for (i, p) in files.iter().enumerate() {
        let field = format!("places[{i}]");
        for (key, value) in [("id", &p.id), ("name", &p.name), ("category", &p.category)] {
            if value.trim().is_empty() {
                return Err(src.error(&format!("{field}.{key}"), "must not be empty"));
            }
        }
        check_name(src, &format!("{field}.name"), &p.name)?;
        check_finite(src, &format!("{field}.center"), &p.center)?;
        src.check_positive(&format!("{field}.size"), p.size[0].min(p.size[1]))?;
        let rect = Rect::from_center_size(p.center, p.size);
        if !bounds.contains_rect(&rect) {
            return Err(src.error(&field, format!("place `{}` lies outside the bounds", p.id)));
        }
        if let Some(other) = places.iter().find(|q| q.id == p.id) {
            return Err(src.error(
                &format!("{field}.id"),
                format!("duplicate place id `{}`", other.id),
            ));
        }
        if let Some(other) = places.iter().find(|q| q.rect.overlaps(&rect)) {
            return Err(src.error(
                &field,
                format!("place `{}` overlaps place `{}`", p.id, other.id),
            ));
        }
        places.push(Place {
            id: p.id.clone(),
            name: p.name.clone(),
            category: p.category.clone(),
            rect,
        });
    }
    Ok(places)
}

fn check_finite(src: &SourceFile, field: &str, values: &[f64]) -> Result<(), ConfigError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(src.error(field, "must be a finite number"))
    }
}

/// Fails unless `name` is a non-empty sequence of syllables in romaji.
pub(crate) fn check_name(src: &SourceFile, field: &str, name: &str) -> Result<(), ConfigError> {
    match parse_romaji(name) {
        Ok(s) if s.len() > MAX_NAME_SYLLABLES => Err(src.error(
            field,
            format!(
                "{} syllables; a name has at most {MAX_NAME_SYLLABLES} (utterances grow with it, and lattice decoding with their square)",
                s.len()
            ),
        )),
        Ok(s) if !s.is_empty() => Ok(()),
        Ok(_) => Err(src.error(field, "must not be empty")),
        Err(e) => Err(src.error(field, format!("not syllable romaji: {e}"))),
    }
}
