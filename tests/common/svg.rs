//! What a test reads from an SVG document the plots drew.
#![allow(dead_code)]

/// What a test reads from an SVG document.
pub struct Svg {
    /// The text of every `<text>`, trimmed.
    pub texts: Vec<String>,
    /// (stroke colour, number of points) of every `<polyline>` but the axes' tick marks (plotters
    /// draws those as black two-point polylines; no series is black).
    pub polylines: Vec<(String, usize)>,
    /// Fill colour of every `<rect>`.
    pub rect_fills: Vec<String>,
    pub circles: usize,
}

pub fn read(svg: &str) -> Svg {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML: {e}\n{svg}"));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let of = |name: &str| {
        doc.descendants()
            .filter(|n| n.is_element() && n.tag_name().name() == name)
            .collect::<Vec<_>>()
    };
    Svg {
        texts: of("text")
            .iter()
            .map(|n| n.text().unwrap_or("").trim().to_owned())
            .collect(),
        polylines: of("polyline")
            .iter()
            .filter(|n| n.attribute("stroke") != Some("#000000"))
            .map(|n| {
                let points = n.attribute("points").unwrap_or("");
                (
                    n.attribute("stroke").unwrap_or("").to_owned(),
                    points.split_whitespace().count(),
                )
            })
            .collect(),
        rect_fills: of("rect")
            .iter()
            .map(|n| n.attribute("fill").unwrap_or("").to_owned())
            .collect(),
        circles: of("circle").len(),
    }
}

impl Svg {
    pub fn has_text(&self, t: &str) -> bool {
        self.texts.iter().any(|x| x == t)
    }
    pub fn count_text(&self, t: &str) -> usize {
        self.texts.iter().filter(|x| *x == t).count()
    }
    pub fn assert_texts(&self, wanted: &[&str]) {
        for t in wanted {
            assert!(self.has_text(t), "no text \"{t}\" in {:?}", self.texts);
        }
    }
}

impl Svg {
    pub fn has_text_containing(&self, t: &str) -> bool {
        self.texts.iter().any(|x| x.contains(t))
    }
}
