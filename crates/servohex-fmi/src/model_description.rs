//! `modelDescription.xml` (FMI 2.0) of an FMU, written from its description and variable table.
//!
//! A plant FMU declares co-simulation and model exchange, a controller FMU co-simulation. The
//! units are declared in `<UnitDefinitions>` with their SI base-unit exponents. In
//! `<ModelStructure>`, a plant's outputs depend on its states (the spool positions and the
//! supply flows also on the commands), a controller's commands on no input: it computes them
//! in `fmi2DoStep`, so a plant and a controller FMU in a loop form no algebraic loop.

use crate::description::Description;
use crate::spec::Kind;
use crate::units::{base_unit, UNITS};
use crate::variables::{Causality, Initial, LegField, Slot, Table, ValueType};
use servohex::Config;
use std::fmt::Write;

/// The log categories an FMU knows, with what they show.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "initialisation, parameters applied, the run rebuilt (only with logging on)"),
    ("logStatusWarning", "a piston entered an end stop"),
    ("logStatusDiscard", "a step left the plant's physical range, or a value is not available"),
    ("logStatusError", "a bad argument or parameter, or a call in the wrong state"),
    ("logStatusFatal", "a defect of servohex caught at the boundary"),
];

/// Characters of `text` escaped for an XML attribute.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            c if (c as u32) < 0x20 && c != '\t' => {}
            c => out.push(c),
        }
    }
    out
}

/// A real as the XML holds it: the shortest text that reads back to the same double.
fn real(v: f64) -> String {
    format!("{v:?}")
}

/// The model description of an FMU: `description` (its GUID set), `config` (named in the
/// model name) and its variable table; `about` is one line on the plant or controller.
pub fn model_description(description: &Description, config: &Config, table: &Table, about: &str) -> String {
    let d = description;
    let plant = d.kind == Kind::Plant;
    let mut x = String::new();
    let kind = if plant { "plant" } else { "controller" };
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="servohex {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(&format!("servohex {kind} {} on {}", d.name, config.name)),
        escape(&d.guid),
        escape(&format!("servohex {kind} {}: {about}; config {}; sample time {} s", d.name, config.name, d.sample_time)),
        d.servohex,
    );
    let id = escape(&d.model_identifier);
    if plant {
        let _ = writeln!(x, r#"  <ModelExchange modelIdentifier="{id}" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true"/>"#);
    }
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true"/>"#
    );
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, _) in UNITS.iter().filter(|(n, _)| table.variables.iter().any(|v| v.unit.as_deref() == Some(*n))) {
        let b = base_unit(name).expect("a unit of UNITS");
        let exponents: String = [("kg", b.kg), ("m", b.m), ("s", b.s), ("A", b.a), ("K", b.k), ("rad", b.rad)]
            .iter()
            .filter(|(_, e)| *e != 0)
            .map(|(u, e)| format!(r#" {u}="{e}""#))
            .collect();
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{exponents}/></Unit>"#, escape(name));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(x, "  <LogCategories>");
    for (name, what) in LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{name}" description="{}"/>"#, escape(what));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="0.0" stepSize="{}"/>"#, real(d.sample_time));
    let _ = writeln!(x, "  <ModelVariables>");
    for (k, v) in table.variables.iter().enumerate() {
        let initial = v.initial.map(|i| format!(r#" initial="{}""#, i.fmi())).unwrap_or_default();
        let _ = writeln!(
            x,
            r#"    <!-- index {} --><ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}>"#,
            k + 1,
            escape(&v.name),
            v.vr,
            escape(&v.description),
            v.causality.fmi(),
            v.variability.fmi(),
        );
        let mut attributes = String::new();
        if let (ValueType::Real, Some(unit)) = (v.value_type, &v.unit) {
            let _ = write!(attributes, r#" unit="{}""#, escape(unit));
        }
        let number = |v: f64| if matches!(table.variables[k].value_type, ValueType::Integer) { format!("{}", v as i64) } else { real(v) };
        for (name, value) in [("start", v.start), ("min", v.min), ("max", v.max)] {
            if let Some(value) = value {
                let _ = write!(attributes, r#" {name}="{}""#, number(value));
            }
        }
        if let Some(j) = v.derivative {
            let _ = write!(attributes, r#" derivative="{j}""#);
        }
        let _ = writeln!(x, "      <{}{attributes}/>", v.value_type.fmi());
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let index = |pred: &dyn Fn(&Slot) -> bool| -> Vec<usize> { table.slots.iter().enumerate().filter(|(_, s)| pred(s)).map(|(k, _)| k + 1).collect() };
    let list = |indices: &[usize]| indices.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(" ");
    let states = list(&index(&|s| matches!(s, Slot::State(_))));
    let states_and_inputs = list(&index(&|s| matches!(s, Slot::State(_) | Slot::Command(_))));
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for k in index(&|_| true).into_iter().filter(|&k| table.variables[k - 1].causality == Causality::Output) {
        let dependencies = match table.slots[k - 1] {
            // computed in fmi2DoStep from the inputs then: no direct feedthrough
            Slot::Command(_) => "",
            Slot::Leg(LegField::Spool | LegField::SupplyFlow, _) => &states_and_inputs,
            _ => &states,
        };
        let _ = writeln!(x, r#"      <Unknown index="{k}" dependencies="{dependencies}"/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let derivatives = index(&|s| matches!(s, Slot::Derivative(_)));
    if !derivatives.is_empty() {
        let _ = writeln!(x, "    <Derivatives>");
        for k in &derivatives {
            let _ = writeln!(x, r#"      <Unknown index="{k}" dependencies="{states_and_inputs}"/>"#);
        }
        let _ = writeln!(x, "    </Derivatives>");
    }
    let initial: Vec<usize> = (1..=table.variables.len())
        .filter(|&k| {
            let v = &table.variables[k - 1];
            v.initial == Some(Initial::Calculated) && (v.causality == Causality::Output || matches!(table.slots[k - 1], Slot::State(_) | Slot::Derivative(_)))
        })
        .collect();
    if !initial.is_empty() {
        // they depend on the parameters and the start pose (the equilibrium): every known
        let _ = writeln!(x, "    <InitialUnknowns>");
        for k in initial {
            let _ = writeln!(x, r#"      <Unknown index="{k}"/>"#);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
