//! The 2-D scene in the world frame: the static styles (and the mirror of the world frame), and
//! each scene's entities as rows, sent as one chunk per entity.

use std::collections::BTreeMap;

use rerun::log::{Chunk, RowId};
use rerun::{
    Arrows2D, AsComponents, Color, LineStrips2D, Points2D, RecordingStream,
    SerializedComponentBatch, TextDocument, TimeCell, TimePoint, Transform3D,
};
use sim_core::math::Vec2;
use sim_core::observe::Scene;
use sim_core::scenario::Scenario;

use super::documents::scenario_markdown;
use super::{FORCE_SCALE_M_PER_N, RerunError, SCENARIO_DOC, TIMELINE, WORLD, nanos};

/// Colours of the scene (RGBA).
mod colour {
    use rerun::{Color, Rgba32};

    const fn rgba(r: u8, g: u8, b: u8, a: u8) -> Color {
        Color(Rgba32::from_unmultiplied_rgba(r, g, b, a))
    }

    pub const OBJECT: Color = rgba(90, 90, 90, 255);
    pub const FINGERS: [Color; 2] = [rgba(31, 119, 180, 255), rgba(255, 127, 14, 255)];
    pub const TIPS: [Color; 2] = [rgba(31, 119, 180, 150), rgba(255, 127, 14, 150)];
    pub const CONTACTS: Color = rgba(214, 39, 40, 255);
    pub const FORCES: Color = rgba(44, 160, 44, 255);
    pub const TIP_LINE: Color = rgba(148, 103, 189, 255);
    pub const CONTACT_LINE: Color = rgba(23, 190, 207, 255);
}

/// The static part: the mirror of the world frame, each scene entity's style (radii in metres,
/// colours, draw order), and the scenario document.
pub(super) fn log_static(rec: &RecordingStream, scenario: &Scenario) -> Result<(), RerunError> {
    let put =
        |path: &str, what: &dyn AsComponents| rec.log_static(path, what).map_err(RerunError::log);
    put(WORLD, &Transform3D::from_scale([1.0, -1.0, 1.0]))?;
    let line = |radius: f32, colour: Color, order: f32| {
        LineStrips2D::update_fields()
            .with_radii([radius])
            .with_colors([colour])
            .with_draw_order(order)
    };
    let points = |radius: f32, colour: Color, order: f32| {
        Points2D::update_fields()
            .with_radii([radius])
            .with_colors([colour])
            .with_draw_order(order)
    };
    put(
        &format!("{WORLD}/object/contour"),
        &line(3e-4, colour::OBJECT, 20.0),
    )?;
    put(
        &format!("{WORLD}/object/centre"),
        &points(6e-4, colour::OBJECT, 21.0),
    )?;
    for i in 0..2 {
        let finger = format!("{WORLD}/finger{}", i + 1);
        put(
            &format!("{finger}/links"),
            &line(6e-4, colour::FINGERS[i], 30.0),
        )?;
        put(
            &format!("{finger}/joints"),
            &points(1.2e-3, colour::FINGERS[i], 31.0),
        )?;
        // The tip's radius is logged with each scene (it is the model's).
        put(
            &format!("{finger}/tip"),
            &Points2D::update_fields()
                .with_colors([colour::TIPS[i]])
                .with_draw_order(10.0),
        )?;
    }
    put(
        &format!("{WORLD}/contacts"),
        &points(7e-4, colour::CONTACTS, 50.0),
    )?;
    put(
        &format!("{WORLD}/forces"),
        &Arrows2D::update_fields()
            .with_radii([2.5e-4])
            .with_colors([colour::FORCES])
            .with_draw_order(45.0),
    )?;
    put(
        &format!("{WORLD}/lines/t1t2"),
        &line(2e-4, colour::TIP_LINE, 40.0),
    )?;
    put(
        &format!("{WORLD}/lines/c1c2"),
        &line(2e-4, colour::CONTACT_LINE, 41.0),
    )?;
    put(
        SCENARIO_DOC,
        &TextDocument::from_markdown(scenario_markdown(scenario)),
    )
}
/// `Vec2` as the SDK's `[f32; 2]` (positions are drawn, not computed with).
#[expect(
    clippy::cast_possible_truncation,
    reason = "drawing precision: f32 holds metres to well under a micrometre here"
)]
fn xy(v: Vec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}
/// The scene entities' rows, one per scene, to be sent as one chunk per entity.
#[derive(Default)]
pub(super) struct SceneChunks {
    rows: BTreeMap<String, Vec<(TimePoint, Vec<SerializedComponentBatch>)>>,
}

impl SceneChunks {
    fn put(&mut self, path: String, time: &TimePoint, what: &dyn AsComponents) {
        self.rows
            .entry(path)
            .or_default()
            .push((time.clone(), what.as_serialized_batches()));
    }

    pub(super) fn add(&mut self, scene: &Scene) {
        let time =
            TimePoint::from([(TIMELINE, TimeCell::from_duration_nanos(nanos(scene.t_secs)))]);
        let mut contour: Vec<[f32; 2]> = scene.contour_m.iter().copied().map(xy).collect();
        if let Some(&first) = contour.first() {
            contour.push(first);
        }
        self.put(
            format!("{WORLD}/object/contour"),
            &time,
            &LineStrips2D::new([contour]),
        );
        self.put(
            format!("{WORLD}/object/centre"),
            &time,
            &Points2D::new([xy(scene.object_position_m)]),
        );
        #[expect(
            clippy::cast_possible_truncation,
            reason = "drawing precision, as for positions"
        )]
        let tip_radius = scene.tip_radius_m as f32;
        for (i, joints) in scene.finger_joints_m.iter().enumerate() {
            let finger = format!("{WORLD}/finger{}", i + 1);
            let points: Vec<[f32; 2]> = joints.iter().copied().map(xy).collect();
            let (tip, others) = points
                .split_last()
                .map_or((None, &[][..]), |(t, o)| (Some(*t), o));
            self.put(
                format!("{finger}/links"),
                &time,
                &LineStrips2D::new([points.clone()]),
            );
            self.put(
                format!("{finger}/joints"),
                &time,
                &Points2D::new(others.iter().copied()),
            );
            self.put(
                format!("{finger}/tip"),
                &time,
                &Points2D::new(tip).with_radii([tip_radius]),
            );
        }
        let [c1, c2] = scene.contact_points_m;
        self.put(
            format!("{WORLD}/contacts"),
            &time,
            &Points2D::new([xy(c1), xy(c2)]),
        );
        // The force on the object points into it: the arrow arrives at the contact.
        let arrows = scene.contact_forces_n.map(|f| f * FORCE_SCALE_M_PER_N);
        self.put(
            format!("{WORLD}/forces"),
            &time,
            &Arrows2D::from_vectors(arrows.map(xy))
                .with_origins([xy(c1 - arrows[0]), xy(c2 - arrows[1])]),
        );
        let tips = [0, 1].map(|i| {
            scene.finger_joints_m[i]
                .last()
                .copied()
                .unwrap_or(scene.object_position_m)
        });
        self.put(
            format!("{WORLD}/lines/t1t2"),
            &time,
            &LineStrips2D::new([[xy(tips[0]), xy(tips[1])]]),
        );
        self.put(
            format!("{WORLD}/lines/c1c2"),
            &time,
            &LineStrips2D::new([[xy(c1), xy(c2)]]),
        );
    }

    pub(super) fn build(self) -> Result<Vec<Chunk>, RerunError> {
        self.rows
            .into_iter()
            .map(|(path, rows)| {
                rows.into_iter()
                    .fold(Chunk::builder(path.as_str()), |b, (time, batches)| {
                        b.with_serialized_batches(RowId::new(), time, batches)
                    })
                    .build()
                    .map_err(RerunError::log)
            })
            .collect()
    }
}
