//! SSP 1.0 `SystemStructure.ssd` parsing (quick-xml), for the subset that libcosim also reads:
//! one `<ssd:System>` with `<ssd:Elements>` of FMU `<ssd:Component>`s (name, source, connectors),
//! inline `<ssd:ParameterBindings>` (`<ssd:ParameterValues><ssv:ParameterSet>`) or external `.ssv`
//! files (`ParameterBinding source=`), `<ssd:Connections>` between component connectors, and
//! `<ssd:DefaultExperiment>` with OSP's `FixedStepAlgorithm baseStepSize` annotation.
//!
//! Elements are matched by local name, so any namespace prefix works.

use std::path::Path;

use fmi2::VarType;
use quick_xml::events::Event;
use quick_xml::Reader;

use crate::value::Value;
use crate::xml_attrs::{attrs, f64_attr, required, Attrs};

/// `kind` of an `<ssd:Connector>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
    Inout,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Connector {
    pub name: String,
    pub kind: ConnectorKind,
    /// `None` when the connector declares no type element (allowed in SSP 1.0).
    pub ty: Option<VarType>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ComponentDecl {
    pub name: String,
    /// The `source` attribute as written (a path relative to the `.ssd`).
    pub source: String,
    pub connectors: Vec<Connector>,
    /// Parameter values in file order (a later one of the same name wins).
    pub parameters: Vec<(String, Value)>,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Endpoint {
    pub component: String,
    pub variable: String,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.component, self.variable)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    pub from: Endpoint,
    pub to: Endpoint,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Experiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// OSP annotation `FixedStepAlgorithm baseStepSize`.
    pub step_size: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SystemDescription {
    pub name: String,
    /// In declared order (this order breaks cycles in the Gauss-Seidel order).
    pub components: Vec<ComponentDecl>,
    pub connections: Vec<Connection>,
    pub default_experiment: Experiment,
}

fn type_of(local: &str) -> Option<VarType> {
    Some(match local {
        "Real" => VarType::Real,
        "Integer" | "Enumeration" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        "String" => VarType::String,
        _ => return None,
    })
}

/// Parses the parameters of an `<ssv:ParameterSet>` document (an external `.ssv` file).
pub fn parse_ssv(xml: &str) -> Result<Vec<(String, Value)>, String> {
    let mut reader = Reader::from_str(xml.strip_prefix('\u{feff}').unwrap_or(xml));
    reader.config_mut().trim_text(true);
    let mut out = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<String> = None;
    let mut root = false;
    loop {
        let ev = reader
            .read_event()
            .map_err(|e| format!("malformed XML at byte {}: {e}", reader.error_position()))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                if stack.pop().as_deref() == Some("Parameter") {
                    current = None;
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let local = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let a = attrs(e)?;
        if stack.is_empty() {
            if local != "ParameterSet" {
                return Err(format!(
                    "root element is <{local}>, expected <ssv:ParameterSet>"
                ));
            }
            root = true;
        }
        parameter_event(&stack, &local, &a, &mut current, &mut out)?;
        if !empty {
            stack.push(local);
        }
    }
    if !root {
        return Err("no <ssv:ParameterSet> element".into());
    }
    Ok(out)
}

fn parameter_event(
    stack: &[String],
    local: &str,
    a: &Attrs,
    current: &mut Option<String>,
    out: &mut Vec<(String, Value)>,
) -> Result<(), String> {
    let parent = stack.last().map(String::as_str);
    if parent == Some("Parameters") && local == "Parameter" {
        *current = Some(required(a, "name", "ssv:Parameter")?.to_owned());
    } else if parent == Some("Parameter") {
        if let (Some(name), Some(ty)) = (current.as_ref(), type_of(local)) {
            let text = required(a, "value", &format!("parameter {name:?}"))?;
            let value = Value::parse(ty, text).map_err(|e| format!("parameter {name:?}: {e}"))?;
            out.push((name.clone(), value));
        }
    }
    Ok(())
}

/// Parses an `.ssd` document. `dir` is where relative `.ssv` sources are read from.
pub fn parse_ssd(xml: &str, dir: Option<&Path>) -> Result<SystemDescription, String> {
    let mut reader = Reader::from_str(xml.strip_prefix('\u{feff}').unwrap_or(xml));
    reader.config_mut().trim_text(true);
    let mut stack: Vec<String> = Vec::new();
    let mut sys = SystemDescription {
        name: String::new(),
        components: Vec::new(),
        connections: Vec::new(),
        default_experiment: Experiment::default(),
    };
    let mut root = false;
    let mut systems = 0;
    let mut open = Open::default();

    loop {
        let ev = reader
            .read_event()
            .map_err(|e| format!("malformed XML at byte {}: {e}", reader.error_position()))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                open.close(&name, &mut sys);
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let local = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let a = attrs(e)?;
        let parent = stack.last().map(String::as_str);
        match (parent, local.as_str()) {
            (None, "SystemStructureDescription") => {
                root = true;
                if let Some(v) = a.get("version") {
                    if !v.starts_with("1.") && v != "1.0" {
                        return Err(format!("SSP version {v:?} is not supported (1.0 is)"));
                    }
                }
                sys.name = a.get("name").cloned().unwrap_or_default();
            }
            (None, other) => {
                return Err(format!(
                    "root element is <{other}>, expected <ssd:SystemStructureDescription>"
                ))
            }
            (Some("SystemStructureDescription"), "System") => {
                systems += 1;
                if systems > 1 {
                    return Err("more than one <ssd:System>".into());
                }
                if let Some(n) = a.get("name") {
                    if sys.name.is_empty() {
                        sys.name = n.clone();
                    }
                }
            }
            (Some("SystemStructureDescription"), "DefaultExperiment") => {
                sys.default_experiment.start_time = f64_attr(&a, "startTime", "DefaultExperiment")?;
                sys.default_experiment.stop_time = f64_attr(&a, "stopTime", "DefaultExperiment")?;
            }
            (Some(_), "FixedStepAlgorithm") if stack.iter().any(|s| s == "DefaultExperiment") => {
                sys.default_experiment.step_size =
                    f64_attr(&a, "baseStepSize", "FixedStepAlgorithm")?;
            }
            (Some("Elements"), "Component") => {
                let name = required(&a, "name", "ssd:Component")?.to_owned();
                let what = format!("component {name:?}");
                if let Some(t) = a.get("type") {
                    if t != "application/x-fmu-sharedlibrary" {
                        return Err(format!("{what}: type {t:?} is not supported (only FMUs)"));
                    }
                }
                let source = required(&a, "source", &what)?.to_owned();
                if sys.components.iter().any(|c| c.name == name) {
                    return Err(format!("component name {name:?} is used twice"));
                }
                open.comp = Some(ComponentDecl {
                    name,
                    source,
                    connectors: Vec::new(),
                    parameters: Vec::new(),
                });
                if empty {
                    open.close("Component", &mut sys);
                }
            }
            (Some("Elements"), other @ ("System" | "SignalDictionaryReference")) => {
                return Err(format!(
                    "<ssd:{other}> inside Elements is not supported (only FMU components)"
                ));
            }
            (Some("Connectors"), "Connector") if stack.iter().any(|s| s == "Component") => {
                let name = required(&a, "name", "ssd:Connector")?.to_owned();
                let kind = match required(&a, "kind", &format!("connector {name:?}"))? {
                    "input" => ConnectorKind::Input,
                    "output" => ConnectorKind::Output,
                    "parameter" => ConnectorKind::Parameter,
                    "calculatedParameter" => ConnectorKind::CalculatedParameter,
                    "inout" => ConnectorKind::Inout,
                    other => return Err(format!("connector {name:?}: unknown kind {other:?}")),
                };
                open.connector = Some((name, kind));
                open.connector_ty = None;
                if empty {
                    open.close("Connector", &mut sys);
                }
            }
            (Some("Connector"), t) if open.connector.is_some() => {
                if let Some(ty) = type_of(t) {
                    open.connector_ty = Some(ty);
                }
            }
            (Some("ParameterBindings"), "ParameterBinding") => {
                if a.contains_key("prefix") {
                    return Err("ParameterBinding prefix is not supported".into());
                }
                if let Some(src) = a.get("source") {
                    let Some(dir) = dir else {
                        return Err(format!(
                            "ParameterBinding source {src:?}: no directory to read it from"
                        ));
                    };
                    let path = dir.join(src);
                    let text = std::fs::read_to_string(&path)
                        .map_err(|e| format!("ParameterBinding source {}: {e}", path.display()))?;
                    let values =
                        parse_ssv(&text).map_err(|e| format!("{}: {e}", path.display()))?;
                    if let Some(c) = open.comp.as_mut() {
                        c.parameters.extend(values);
                    }
                }
            }
            (Some("ParameterValues"), "ParameterSet") => open.in_values = true,
            (Some(_), l) if open.in_values => {
                let mut out = Vec::new();
                parameter_event(&stack, l, &a, &mut open.param, &mut out)?;
                if let Some(c) = open.comp.as_mut() {
                    c.parameters.extend(out);
                }
            }
            (Some("Connections"), "Connection") => {
                let what = "ssd:Connection";
                let (Some(se), Some(ee)) = (a.get("startElement"), a.get("endElement")) else {
                    return Err(format!(
                        "{what} {:?} -> {:?}: connections to the system's own connectors are not supported (startElement and endElement are required)",
                        a.get("startConnector").cloned().unwrap_or_default(),
                        a.get("endConnector").cloned().unwrap_or_default()
                    ));
                };
                sys.connections.push(Connection {
                    from: Endpoint {
                        component: se.clone(),
                        variable: required(&a, "startConnector", what)?.to_owned(),
                    },
                    to: Endpoint {
                        component: ee.clone(),
                        variable: required(&a, "endConnector", what)?.to_owned(),
                    },
                });
            }
            (
                Some("Connection"),
                "LinearTransformation"
                | "BooleanMappingTransformation"
                | "IntegerMappingTransformation"
                | "EnumerationMappingTransformation",
            ) => {
                return Err(format!(
                    "connection transformations (<ssc:{local}>) are not supported"
                ));
            }
            _ => {}
        }
        if !empty {
            stack.push(local);
        }
    }
    if !root {
        return Err("no <ssd:SystemStructureDescription> element".into());
    }
    if !stack.is_empty() {
        return Err(format!(
            "unexpected end of document inside <{}>",
            stack.join("><")
        ));
    }
    if systems == 0 {
        return Err("no <ssd:System> element".into());
    }
    if sys.components.is_empty() {
        return Err("the system has no components".into());
    }
    Ok(sys)
}

/// The elements being read whose end completes them.
#[derive(Default)]
struct Open {
    comp: Option<ComponentDecl>,
    connector: Option<(String, ConnectorKind)>,
    connector_ty: Option<VarType>,
    param: Option<String>,
    in_values: bool,
}

impl Open {
    /// At the end of element `name`: a component or connector goes where it belongs.
    fn close(&mut self, name: &str, sys: &mut SystemDescription) {
        match name {
            "Component" => {
                if let Some(c) = self.comp.take() {
                    sys.components.push(c);
                }
            }
            "Connector" => {
                if let (Some((n, kind)), Some(c)) = (self.connector.take(), self.comp.as_mut()) {
                    c.connectors.push(Connector {
                        name: n,
                        kind,
                        ty: self.connector_ty.take(),
                    });
                }
            }
            "Parameter" => self.param = None,
            "ParameterSet" => self.in_values = false,
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="demo"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="sys">
    <ssd:Elements>
      <ssd:Component name="a" type="application/x-fmu-sharedlibrary" source="fmus/a.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="on" kind="output"><ssc:Boolean/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="initial">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="1.5"/></ssv:Parameter>
                  <ssv:Parameter name="n"><ssv:Integer value="-3"/></ssv:Parameter>
                  <ssv:Parameter name="b"><ssv:Boolean value="true"/></ssv:Parameter>
                  <ssv:Parameter name="s"><ssv:String value="x &amp; y"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="b.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="1" stopTime="10">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.5"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;

    #[test]
    fn parses_components_parameters_connections_and_experiment() {
        let s = parse_ssd(SSD, None).unwrap();
        assert_eq!(s.name, "demo");
        assert_eq!(s.components.len(), 2);
        let a = &s.components[0];
        assert_eq!((a.name.as_str(), a.source.as_str()), ("a", "fmus/a.fmu"));
        assert_eq!(
            a.connectors,
            vec![
                Connector {
                    name: "y".into(),
                    kind: ConnectorKind::Output,
                    ty: Some(VarType::Real)
                },
                Connector {
                    name: "on".into(),
                    kind: ConnectorKind::Output,
                    ty: Some(VarType::Boolean)
                },
            ]
        );
        assert_eq!(
            a.parameters,
            vec![
                ("k".into(), Value::Real(1.5)),
                ("n".into(), Value::Integer(-3)),
                ("b".into(), Value::Boolean(true)),
                ("s".into(), Value::String("x & y".into())),
            ]
        );
        assert_eq!(s.components[1].name, "b");
        assert!(s.components[1].parameters.is_empty());
        assert_eq!(s.connections.len(), 1);
        assert_eq!(s.connections[0].from.to_string(), "a.y");
        assert_eq!(s.connections[0].to.to_string(), "b.u");
        assert_eq!(
            s.default_experiment,
            Experiment {
                start_time: Some(1.0),
                stop_time: Some(10.0),
                step_size: Some(0.5)
            }
        );
    }

    fn check_err(xml: &str, needle: &str) {
        let err = parse_ssd(xml, None).unwrap_err();
        assert!(
            err.contains(needle),
            "error {err:?} should mention {needle:?}"
        );
    }

    #[test]
    fn rejects_what_it_cannot_run() {
        check_err(
            "<ssd:SystemStructureDescription><ssd:System>",
            "end of document",
        );
        check_err("<x/>", "root element");
        check_err(
            "<SystemStructureDescription version=\"1.0\"/>",
            "no <ssd:System>",
        );
        check_err(
            "<SystemStructureDescription><System><Elements/></System></SystemStructureDescription>",
            "no components",
        );
        check_err(
            "<SystemStructureDescription><System><Elements><Component name=\"a\"/></Elements></System></SystemStructureDescription>",
            "no source",
        );
        check_err(
            "<SystemStructureDescription><System><Elements><Component name=\"a\" source=\"a.fmu\"/><Component name=\"a\" source=\"b.fmu\"/></Elements></System></SystemStructureDescription>",
            "used twice",
        );
        check_err(
            "<SystemStructureDescription><System><Elements><Component name=\"a\" source=\"a.fmu\"/></Elements><Connections><Connection startConnector=\"y\" endElement=\"a\" endConnector=\"u\"/></Connections></System></SystemStructureDescription>",
            "system's own connectors",
        );
        check_err(
            "<SystemStructureDescription><System><Elements><Component name=\"a\" source=\"a.fmu\"><ParameterBindings><ParameterBinding><ParameterValues><ParameterSet><Parameters><Parameter name=\"k\"><Real value=\"x\"/></Parameter></Parameters></ParameterSet></ParameterValues></ParameterBinding></ParameterBindings></Component></Elements></System></SystemStructureDescription>",
            "not a finite Real",
        );
    }

    #[test]
    fn reads_external_parameter_files() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("p.ssv"),
            r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#,
        )
        .unwrap();
        let xml = r#"<SystemStructureDescription><System><Elements><Component name="a" source="a.fmu"><ParameterBindings><ParameterBinding source="p.ssv"/></ParameterBindings></Component></Elements></System></SystemStructureDescription>"#;
        let s = parse_ssd(xml, Some(dir.path())).unwrap();
        assert_eq!(
            s.components[0].parameters,
            vec![("k".into(), Value::Real(2.0))]
        );
    }
}
