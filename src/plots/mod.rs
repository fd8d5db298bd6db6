//! Plots as SVG: the time series of one simulation, a study's success matrices and box plots,
//! a channel of several simulations overlaid, and the wheel rig's curves (the study's Figs. 5,
//! 11–19).
//!
//! Pure functions from the result types to an SVG document (`String`); no I/O. Every plot has
//! axes with units, a legend where it has more than one series, and the colours of [`PALETTE`].
//! Text is written as SVG `<text>` elements (plotters' SVG backend, no font files).
//!
//! A plot that has nothing to show (an outcome without a series, a failed run's loss breakdown,
//! a study without a successful case) is a [`PlotError`] saying why; [`notice_svg`] turns any
//! such error into a small readable SVG for a client that wants an image either way.
//!
//! Module direction: `plots` uses `sim` and `study`, never the reverse; the API calls it.

mod chart;
mod field;
mod rig;
mod simulation;
mod study;

pub use chart::{MAX_LINE_POINTS, PALETTE};
pub use field::{field_map, field_plot, speed_tradeoff};
pub use rig::wheel_curves;
pub use simulation::{compare, losses, simulation_plot};
pub use study::{box_plot, study_plot, success_matrix};

/// What kind of job a plot is drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotSource {
    /// One simulation (`simulate`): drawn from its [`crate::sim::Outcome`].
    Simulation,
    /// A study: drawn from its [`crate::study::report::StudyReport`].
    Study,
    /// A wheel-rig sweep (`wheel-curve`): drawn from its [`crate::sim::rig::WheelCurve`].
    WheelCurve,
    /// A field plan (`field-plan`): drawn from its [`crate::field::FieldPlan`] and the
    /// validated request.
    FieldPlan,
}

impl PlotSource {
    /// The kind as a word for messages.
    pub fn word(self) -> &'static str {
        match self {
            PlotSource::Simulation => "simulation",
            PlotSource::Study => "study",
            PlotSource::WheelCurve => "wheel curve",
            PlotSource::FieldPlan => "field plan",
        }
    }
}

macro_rules! plot_names {
    ($( $(#[$doc:meta])* $variant:ident = $text:literal, $source:ident, $title:literal; )*) => {
        /// The plots a job has, by the name the API serves them under
        /// (`GET /api/v1/jobs/{id}/plots/{name}.svg`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum PlotName {
            $( $(#[$doc])* $variant, )*
        }

        impl PlotName {
            /// Every plot, simulation plots first.
            pub const ALL: &'static [PlotName] = &[$(PlotName::$variant),*];

            /// The name in URLs (`speed`, `success_matrix`, …).
            pub fn name(self) -> &'static str {
                match self { $( PlotName::$variant => $text, )* }
            }

            /// The kind of job the plot is drawn from.
            pub fn source(self) -> PlotSource {
                match self { $( PlotName::$variant => PlotSource::$source, )* }
            }

            /// A title for people.
            pub fn title(self) -> &'static str {
                match self { $( PlotName::$variant => $title, )* }
            }
        }
    };
}

plot_names! {
    /// Robot speed and the cycle's reference speed against time.
    Speed = "speed", Simulation, "Speed";
    /// Longitudinal slip of the front, rear and harrow axles.
    Slip = "slip", Simulation, "Slip per axle";
    /// Longitudinal tire force per axle.
    LongitudinalForce = "longitudinal_force", Simulation, "Longitudinal tire force per axle";
    /// Wheel sinkage per axle.
    Sinkage = "sinkage", Simulation, "Wheel sinkage per axle";
    /// Mechanical power of each motor.
    MotorPower = "motor_power", Simulation, "Motor power";
    /// Battery state of charge and terminal power.
    Battery = "battery", Simulation, "Battery";
    /// Horizontal hook force of the harrow on the robot.
    Draft = "draft", Simulation, "Hook draft force";
    /// Draft force and depth of each tine row.
    Tines = "tines", Simulation, "Tine rows";
    /// The main cycle's loss breakdown per km (the study's Fig. 13).
    Losses = "losses", Simulation, "Energy losses per km";
    /// Success matrices: depth × speed per robot and soil, Wh/km or the failure (Fig. 11).
    SuccessMatrix = "success_matrix", Study, "Success matrix";
    /// Box plots of Wh/km per robot and soil (Fig. 12).
    BoxPlot = "box_plot", Study, "Energy consumption per robot and soil";
    /// Longitudinal force, torque and sinkage against slip (Fig. 5).
    WheelCurve = "wheel_curve", WheelCurve, "Wheel rig";
    /// The legs of every robot over the field, coloured by state of charge; depot and charges.
    FieldMap = "field_map", FieldPlan, "Field plan map";
    /// Total energy and finishing time against the working speed (`speed_kmh: "auto"`).
    SpeedTradeoff = "speed_tradeoff", FieldPlan, "Speed trade-off";
}

impl PlotName {
    /// The plot of this name; `Err` names the unknown name and lists the known ones.
    pub fn parse(name: &str) -> Result<PlotName, PlotError> {
        PlotName::ALL
            .iter()
            .copied()
            .find(|p| p.name() == name)
            .ok_or_else(|| PlotError::UnknownPlot {
                name: name.to_owned(),
                known: PlotName::ALL
                    .iter()
                    .map(|p| p.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The plots of one kind of job, in list order.
    pub fn of(source: PlotSource) -> Vec<PlotName> {
        PlotName::ALL
            .iter()
            .copied()
            .filter(|p| p.source() == source)
            .collect()
    }
}

impl std::fmt::Display for PlotName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a plot could not be drawn. Every variant but [`PlotError::Draw`] is about the request or
/// the data (a client error or missing data); `Draw` is an internal error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    #[error("unknown plot \"{name}\"; known plots: {known}")]
    UnknownPlot { name: String, known: String },
    #[error("the plot \"{plot}\" is drawn from a {wanted} job; this job is a {actual}")]
    WrongSource {
        plot: PlotName,
        wanted: &'static str,
        actual: &'static str,
    },
    #[error(
        "{label} recorded no time series (its request had output.series_interval_s null, or the run stopped before its first sample)"
    )]
    NoSeries { label: String },
    #[error("{label} recorded none of the channels this plot needs ({channels})")]
    MissingChannels { label: String, channels: String },
    #[error("unknown series channel \"{0}\"")]
    UnknownChannel(String),
    #[error("a comparison needs at least one simulation")]
    NothingToCompare,
    #[error("{0}")]
    NoData(String),
    #[error("drawing the SVG failed: {0}")]
    Draw(String),
}

impl PlotError {
    /// Whether the error is about what the client asked for or the data it named (as opposed
    /// to an internal error).
    pub fn is_client_error(&self) -> bool {
        !matches!(self, PlotError::Draw(_))
    }
}

/// A small SVG that says why a plot could not be drawn, for a client that shows an image
/// either way (an `<img>` of the dashboard).
pub fn notice_svg(title: &str, error: &PlotError) -> String {
    chart::notice(title, &error.to_string())
}

/// What a job's plots are drawn from: its outcome, report or curve, read back from the store
/// (for a study that is still running, the report of its finished cases).
#[derive(Debug, Clone)]
pub enum Subject {
    Simulation(Box<crate::sim::Outcome>),
    Study(Box<crate::study::report::StudyReport>),
    /// A wheel-rig sweep with its label (the soil).
    WheelCurve(String, Box<crate::sim::rig::WheelCurve>),
    /// A field plan with its validated request (the field in local metres).
    FieldPlan(
        Box<crate::field::ValidFieldPlan>,
        Box<crate::field::FieldPlan>,
    ),
}

impl Subject {
    pub fn source(&self) -> PlotSource {
        match self {
            Subject::Simulation(_) => PlotSource::Simulation,
            Subject::Study(_) => PlotSource::Study,
            Subject::WheelCurve(..) => PlotSource::WheelCurve,
            Subject::FieldPlan(..) => PlotSource::FieldPlan,
        }
    }
}

/// The plot `name` of a job, or why it cannot be drawn (a plot of another kind of job among
/// them).
pub fn draw(name: PlotName, subject: &Subject) -> Result<String, PlotError> {
    match subject {
        Subject::Simulation(o) if name.source() == PlotSource::Simulation => {
            simulation_plot(name, o)
        }
        Subject::Study(r) if name.source() == PlotSource::Study => study_plot(name, r),
        Subject::WheelCurve(label, c) if name.source() == PlotSource::WheelCurve => {
            wheel_curves(&[(label.as_str(), c)])
        }
        Subject::FieldPlan(valid, plan) if name.source() == PlotSource::FieldPlan => {
            field_plot(name, valid, plan)
        }
        _ => Err(PlotError::WrongSource {
            plot: name,
            wanted: name.source().word(),
            actual: subject.source().word(),
        }),
    }
}

/// One entry of [`catalog`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct PlotInfo {
    pub name: &'static str,
    pub title: &'static str,
    /// `simulation`, `study`, `wheel_curve` or `field_plan`: the kind of job it is drawn from.
    pub source: &'static str,
}

/// What the API lists at `GET /api/v1/plots`: every plot by name, and the series channels a
/// comparison can overlay.
#[derive(Debug, Clone, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct PlotCatalog {
    pub plots: Vec<PlotInfo>,
    pub channels: &'static [crate::sim::outcome::ChannelInfo],
}

/// Every plot and channel (see [`PlotCatalog`]).
pub fn catalog() -> PlotCatalog {
    PlotCatalog {
        plots: PlotName::ALL
            .iter()
            .map(|p| PlotInfo {
                name: p.name(),
                title: p.title(),
                source: match p.source() {
                    PlotSource::Simulation => "simulation",
                    PlotSource::Study => "study",
                    PlotSource::WheelCurve => "wheel_curve",
                    PlotSource::FieldPlan => "field_plan",
                },
            })
            .collect(),
        channels: crate::sim::outcome::CHANNELS,
    }
}

/// A [`crate::sim::outcome::Series`] from stored columns (names and values, `time_s` among
/// them), each channel with its unit: how the API gives a stored series back to the plots.
pub fn series_from_columns(
    interval_s: f64,
    names: &[String],
    data: &[Vec<f64>],
) -> crate::sim::outcome::Series {
    crate::sim::outcome::Series {
        interval_s,
        columns: names
            .iter()
            .zip(data)
            .map(|(name, values)| crate::sim::outcome::Column {
                name: name.clone(),
                unit: crate::sim::outcome::channel_info(name)
                    .map_or("", |c| c.unit)
                    .to_owned(),
                values: values.clone(),
            })
            .collect(),
    }
}
