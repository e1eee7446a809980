//! The recipe's JSON Schema, generated from the types the parser reads (schemars derives
//! on `recipe` and the option enums it uses; serde's `rename_all`, `default` and
//! `deny_unknown_fields` carry over). The types with hand-written deserializers get
//! hand-written schemas here, next to each other: a marker place (a vertex index or a
//! mapping), `apex` and `neutral_frame` (`auto` or a row), a mesh's `units` (a name or
//! metres per unit). `facebake schema` writes it;
//! docs/recipe.schema.json is that output, checked by a test.

use std::borrow::Cow;

use schemars::{JsonSchema, Schema, SchemaGenerator, generate::SchemaSettings, json_schema};

use super::{ApexSpec, MarkerPlace, MarkerSpec, MeshUnits, NeutralSpec, Recipe};

impl JsonSchema for MarkerSpec {
    fn schema_name() -> Cow<'static, str> {
        "MarkerSpec".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let place = generator.subschema_for::<MarkerPlace>();
        json_schema!({
            "description": "Where the marker sits on the target: a vertex index, or a mapping with `vertex`, `triangle` + `bary`, or `point` (and an optional `weight`).",
            "anyOf": [
                { "type": "integer", "minimum": 0, "description": "a vertex index" },
                place
            ]
        })
    }
}

/// `as:`: one of the 41-marker layout's names.
pub(super) fn layout_marker(_: &mut SchemaGenerator) -> Schema {
    let names: Vec<&str> = crate::retarget::regions::LAYOUT
        .iter()
        .map(|(n, _, _)| *n)
        .collect();
    json_schema!({
        "description": "For a map of another marker layout: the marker of the 41-marker layout this one stands for. Its region and side turn on the refinements that need them: the lip pull, the lip line's tension, the jaw bulge.",
        "enum": names
    })
}

/// `auto` or a 0-based row of the mocap file.
fn auto_or_row(description: &str) -> Schema {
    json_schema!({
        "description": description,
        "anyOf": [
            { "const": "auto" },
            { "type": "integer", "minimum": 0 }
        ]
    })
}

impl JsonSchema for ApexSpec {
    fn schema_name() -> Cow<'static, str> {
        "ApexSpec".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        auto_or_row(
            "The keyshape's frame: `auto` (the frame of largest vertex motion) or a 0-based row.",
        )
    }
}

impl JsonSchema for NeutralSpec {
    fn schema_name() -> Cow<'static, str> {
        "NeutralSpec".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        auto_or_row(
            "The rest pose: a 0-based row of the file, or `auto` (the calm frame nearest to the median pose).",
        )
    }
}

impl JsonSchema for MeshUnits {
    fn schema_name() -> Cow<'static, str> {
        "MeshUnits".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "description": "Units of an OBJ's coordinates: `mm`, `cm`, `m`, or metres per unit (a positive number, for a mesh in arbitrary units).",
            "anyOf": [
                { "enum": ["mm", "cm", "m"] },
                { "type": "number", "exclusiveMinimum": 0 }
            ]
        })
    }
}

/// The recipe schema (JSON Schema draft-07, which editors' YAML plugins read), as JSON.
pub fn recipe_schema() -> serde_json::Value {
    let mut schema = SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<Recipe>();
    schema.insert(
        "title".into(),
        "facebake recipe (version 1); reference: docs/recipe.md".into(),
    );
    serde_json::to_value(&schema).expect("schemas serialize")
}

/// The text of docs/recipe.schema.json.
pub fn recipe_schema_text() -> String {
    serde_json::to_string_pretty(&recipe_schema()).expect("JSON serializes") + "\n"
}
