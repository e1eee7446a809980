//! The recipe's JSON Schema: generated from the parser's types, checked in as
//! docs/recipe.schema.json, and in agreement with the parser on real and broken recipes.

use serde_json::Value;

use crate::util::root;

/// A small JSON Schema (draft-07) validator for the keywords the generated schema uses.
/// An unknown keyword panics, so the schema cannot grow a rule this test silently skips.
fn valid(schema: &Value, root_schema: &Value, v: &Value, at: &str, errors: &mut Vec<String>) {
    let Some(obj) = schema.as_object() else {
        if schema == &Value::Bool(false) {
            errors.push(format!("{at}: not allowed"));
        }
        return;
    };
    for (k, rule) in obj {
        match k.as_str() {
            "$schema" | "title" | "description" | "default" | "definitions" | "format" => {}
            "$ref" => {
                let name = rule
                    .as_str()
                    .unwrap()
                    .strip_prefix("#/definitions/")
                    .unwrap();
                let target = &root_schema["definitions"][name];
                assert!(!target.is_null(), "dangling $ref {name}");
                let mut sub = Vec::new();
                valid(target, root_schema, v, at, &mut sub);
                errors.extend(sub);
            }
            "type" => {
                let types: Vec<&str> = match rule {
                    Value::String(s) => vec![s.as_str()],
                    Value::Array(a) => a.iter().map(|t| t.as_str().unwrap()).collect(),
                    _ => panic!("type {rule}"),
                };
                let ok = types.iter().any(|t| match *t {
                    "null" => v.is_null(),
                    "boolean" => v.is_boolean(),
                    "integer" => v.is_i64() || v.is_u64(),
                    "number" => v.is_number(),
                    "string" => v.is_string(),
                    "array" => v.is_array(),
                    "object" => v.is_object(),
                    other => panic!("type {other}"),
                });
                if !ok {
                    errors.push(format!("{at}: {}", format_args!("{v} is not {types:?}")));
                }
            }
            "enum" => {
                if !rule.as_array().unwrap().contains(v) {
                    errors.push(format!(
                        "{at}: {}",
                        format_args!("{v} is not one of {rule}")
                    ));
                }
            }
            "const" => {
                if rule != v {
                    errors.push(format!("{at}: {}", format_args!("{v} is not {rule}")));
                }
            }
            "minimum" | "maximum" | "exclusiveMinimum" => {
                if let (Some(x), Some(b)) = (v.as_f64(), rule.as_f64())
                    && ((k == "minimum" && x < b)
                        || (k == "maximum" && x > b)
                        || (k == "exclusiveMinimum" && x <= b))
                {
                    errors.push(format!(
                        "{at}: {}",
                        format_args!("{x} is out of range ({k} {b})")
                    ));
                }
            }
            "minLength" | "maxLength" => {
                if let (Some(s), Some(n)) = (v.as_str(), rule.as_u64()) {
                    let len = s.chars().count() as u64;
                    if (k == "minLength" && len < n) || (k == "maxLength" && len > n) {
                        errors.push(format!("{at}: {}", format_args!("`{s}`: {k} {n}")));
                    }
                }
            }
            "minItems" | "maxItems" => {
                if let (Some(a), Some(n)) = (v.as_array(), rule.as_u64()) {
                    let len = a.len() as u64;
                    if (k == "minItems" && len < n) || (k == "maxItems" && len > n) {
                        errors.push(format!(
                            "{at}: {}",
                            format_args!("{} items: {k} {n}", a.len())
                        ));
                    }
                }
            }
            "items" => {
                for (i, item) in v.as_array().into_iter().flatten().enumerate() {
                    valid(rule, root_schema, item, &format!("{at}[{i}]"), errors);
                }
            }
            "required" => {
                if let Some(o) = v.as_object() {
                    for r in rule.as_array().unwrap() {
                        if !o.contains_key(r.as_str().unwrap()) {
                            errors.push(format!("{at}: `{}` is required", r.as_str().unwrap()));
                        }
                    }
                }
            }
            "properties" => {
                for (name, value) in v.as_object().into_iter().flatten() {
                    if let Some(p) = rule.get(name) {
                        valid(p, root_schema, value, &format!("{at}.{name}"), errors);
                    }
                }
            }
            "additionalProperties" => {
                let known = obj.get("properties").and_then(Value::as_object);
                for (name, value) in v.as_object().into_iter().flatten() {
                    if known.is_some_and(|p| p.contains_key(name)) {
                        continue;
                    }
                    if rule == &Value::Bool(false) {
                        errors.push(format!("{at}: unknown key `{name}`"));
                    } else {
                        valid(rule, root_schema, value, &format!("{at}.{name}"), errors);
                    }
                }
            }
            "anyOf" | "oneOf" | "allOf" => {
                let passing = rule
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|s| {
                        let mut sub = Vec::new();
                        valid(s, root_schema, v, at, &mut sub);
                        sub.is_empty()
                    })
                    .count();
                let n = rule.as_array().unwrap().len();
                let ok = match k.as_str() {
                    "anyOf" => passing >= 1,
                    "oneOf" => passing == 1,
                    _ => passing == n,
                };
                if !ok {
                    errors.push(format!(
                        "{at}: {}",
                        format_args!("{v} matches {passing} of the {n} {k} alternatives")
                    ));
                }
            }
            other => panic!("the schema uses `{other}`, which this validator does not check"),
        }
    }
}

fn schema() -> Value {
    facebake::pipeline::recipe::schema::recipe_schema()
}

/// The schema's errors for a YAML recipe text.
fn schema_errors(yaml: &str) -> Vec<String> {
    let v: Value = serde_norway::from_str(yaml).unwrap();
    let s = schema();
    let mut errors = Vec::new();
    valid(&s, &s, &v, "recipe", &mut errors);
    errors
}

#[test]
fn the_checked_in_schema_is_the_generated_one() {
    let on_disk = std::fs::read_to_string(root().join("docs/recipe.schema.json")).unwrap();
    assert!(
        on_disk == facebake::pipeline::recipe::schema::recipe_schema_text(),
        "docs/recipe.schema.json is out of date: run `facebake schema -o docs/recipe.schema.json`"
    );
}

#[test]
fn every_recipe_in_the_repository_validates() {
    let mut files = vec![root().join("recipes/demo.yaml")];
    for e in std::fs::read_dir(root().join("recipes/real")).unwrap() {
        files.push(e.unwrap().path());
    }
    assert!(files.len() >= 3);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let errors = schema_errors(&text);
        assert!(errors.is_empty(), "{}: {errors:#?}", f.display());
        facebake::pipeline::recipe::parse(&text, &f).unwrap();
    }
}

#[test]
fn the_schema_and_the_parser_agree_on_good_and_broken_recipes() {
    let base = std::fs::read_to_string(root().join("recipes/demo.yaml")).unwrap();
    let cases: &[(&str, &str, bool)] = &[
        ("unchanged", "", true),
        ("a misspelt key", "  constraint_weight: 5.0", false),
        ("an unknown enum value", "  weights: convex ", false),
        ("a string for a number", "  constraint_weight: 5.0 ", false),
        ("version 2", "version: 1", false),
        ("apex auto", "apex: auto", true),
        ("apex as a row", "apex: auto", true),
        ("apex as a word", "apex: auto", false),
        ("neutral_frame auto", "    neutral_frame: 0", true),
        (
            "an inline short marker",
            "    marker_file: ../fixtures/demo_head.markers.yaml",
            true,
        ),
        (
            "an inline marker mapping",
            "    marker_file: ../fixtures/demo_head.markers.yaml",
            true,
        ),
        (
            "a marker as a string",
            "    marker_file: ../fixtures/demo_head.markers.yaml",
            false,
        ),
        (
            "an unknown marker key",
            "    marker_file: ../fixtures/demo_head.markers.yaml",
            false,
        ),
        ("frames with 3 numbers", "frames: [30, 99]", false),
        ("a one-character separator", "    up_axis: y", true),
        ("a two-character separator", "    up_axis: y", false),
        ("no characters", "characters:\n", false),
        ("a take", "solve:\n", true),
        ("a take with an unknown key", "solve:\n", false),
        ("a take without a file", "solve:\n", false),
    ];
    let replacement = |name: &str| -> &str {
        match name {
            "a misspelt key" => "  constriant_weight: 5.0",
            "an unknown enum value" => "  weights: convexx ",
            "a string for a number" => "  constraint_weight: heavy ",
            "version 2" => "version: 2",
            "apex auto" => "apex: auto",
            "apex as a row" => "apex: 400",
            "apex as a word" => "apex: top",
            "neutral_frame auto" => "    neutral_frame: auto",
            "an inline short marker" => "    markers: { Chin: 12 }",
            "an inline marker mapping" => {
                "    markers: { Chin: { triangle: 3, bary: [0.2, 0.3, 0.5], weight: 2 } }"
            }
            "a marker as a string" => "    markers: { Chin: twelve }",
            "an unknown marker key" => "    markers: { Chin: { vertx: 12 } }",
            "frames with 3 numbers" => "frames: [30, 99, 100]",
            "a one-character separator" => "    up_axis: y\n    csv: { separator: \";\" }",
            "a two-character separator" => "    up_axis: y\n    csv: { separator: \";;\" }",
            "no characters" => "characters_:\n",
            "a take" => {
                "takes:\n  - { name: talk, file: ../fixtures/livelink_take.csv, characters: [demo_head], timecode_rate: 60, head_motion: false }\nsolve:\n"
            }
            "a take with an unknown key" => {
                "takes:\n  - { name: talk, file: ../fixtures/livelink_take.csv, rate: 60 }\nsolve:\n"
            }
            "a take without a file" => "takes:\n  - { name: talk }\nsolve:\n",
            _ => "",
        }
    };
    for &(name, from, ok) in cases {
        let text = if from.is_empty() {
            base.clone()
        } else {
            assert!(
                base.contains(from),
                "{name}: `{from}` not in the demo recipe"
            );
            base.replacen(from, replacement(name), 1)
        };
        let errors = schema_errors(&text);
        let parsed = facebake::pipeline::recipe::parse(&text, std::path::Path::new("demo.yaml"));
        assert_eq!(errors.is_empty(), ok, "{name}: schema says {errors:?}");
        assert_eq!(parsed.is_ok(), ok, "{name}: parser says {parsed:?}");
    }
}

#[test]
fn docs_recipe_md_names_every_key_of_the_schema() {
    let doc = std::fs::read_to_string(root().join("docs/recipe.md")).unwrap();
    let s = schema();
    let mut keys: Vec<&str> = s["properties"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    for def in s["definitions"].as_object().unwrap().values() {
        if let Some(p) = def["properties"].as_object() {
            keys.extend(p.keys().map(String::as_str));
        }
    }
    keys.sort_unstable();
    keys.dedup();
    let missing: Vec<&str> = keys
        .into_iter()
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/recipe.md does not document {missing:?}"
    );
}
