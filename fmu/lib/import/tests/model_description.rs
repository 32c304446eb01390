//! The model-description reader on a hand-written FMI 2.0 file unlike ours: both
//! interfaces, declared types, display units, annotations, omitted defaults.

use twr_import::model_description::{
    BaseType, Causality, Initial, ModelDescription, SimpleTypeKind, Variability, VariableKind,
};

const SAMPLE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- written by hand for this test -->
<fmiModelDescription
  xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  fmiVersion="2.0" modelName="Sample &amp; Co" guid="{1234-abcd}"
  description="A sample" generationTool="hand" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="SampleME" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="SampleCS" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="1" canSerializeFMUstate="false">
    <SourceFiles><File name="all.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="K"><BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="273.15"/>
    </Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Temperature"><Real quantity="ThermodynamicTemperature" unit="K" min="0"/></SimpleType>
    <SimpleType name="Mode" description="operating mode">
      <Enumeration>
        <Item name="off" value="0"/>
        <Item name="heat" value="5" description="heating"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logAll"/></LogCategories>
  <DefaultExperiment startTime="1" stopTime="3.5" stepSize="1e-3"/>
  <VendorAnnotations><Tool name="x"><anything start="no"/></Tool></VendorAnnotations>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="temp" valueReference="1" causality="output">
      <Real declaredType="Temperature"/>
      <Annotations><Tool name="y"><Real start="99"/></Tool></Annotations>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="der(temp)" valueReference="2"><Real derivative="2" unit="K/s"/></ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="5"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="tunable" initial="exact" description="count">
      <Integer start="-3" min="-10" max="10"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="on" valueReference="1" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="a &lt;b&gt;"/></ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="v" valueReference="4" causality="input"><Real unit="m/s" start="INF" min="-1.5e2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="" /></Outputs>
    <Derivatives><Unknown index="3" dependencies="2 8" dependenciesKind="dependent fixed"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/><Unknown index="3"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

#[test]
fn reads_the_header_interfaces_and_experiment() {
    let md = ModelDescription::parse(SAMPLE).unwrap();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Sample & Co");
    assert_eq!(md.guid, "{1234-abcd}");
    assert_eq!(md.generation_tool.as_deref(), Some("hand"));
    assert_eq!(md.model_identifier().unwrap(), "SampleCS");
    assert_eq!(md.model_exchange_identifier.as_deref(), Some("SampleME"));
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state);
    assert!(!cs.can_serialize_fmu_state);
    assert!(!cs.can_interpolate_inputs);
    let de = md.default_experiment;
    assert_eq!(de.start_time, Some(1.0));
    assert_eq!(de.stop_time, Some(3.5));
    assert_eq!(de.tolerance, None);
    assert_eq!(de.step_size, Some(1e-3));
}

#[test]
fn reads_units_and_type_definitions() {
    let md = ModelDescription::parse(SAMPLE).unwrap();
    assert_eq!(md.units.len(), 2);
    let kelvin = &md.units[0];
    assert_eq!(kelvin.name, "K");
    assert_eq!(
        kelvin.base_unit.unwrap().exponents,
        [0, 0, 0, 0, 1, 0, 0, 0]
    );
    assert_eq!(kelvin.display_units[0].name, "degC");
    assert_eq!(kelvin.display_units[0].offset, 273.15);
    assert_eq!(kelvin.display_units[0].factor, 1.0);
    assert_eq!(
        md.units[1].base_unit.unwrap().exponents,
        [0, 1, -1, 0, 0, 0, 0, 0]
    );

    let items = md.enumeration_items("Mode").unwrap();
    assert_eq!(items.len(), 2);
    assert_eq!((items[1].name.as_str(), items[1].value), ("heat", 5));
    assert_eq!(items[1].description.as_deref(), Some("heating"));
    let temperature = md.type_definition("Temperature").unwrap();
    assert!(matches!(
        &temperature.kind,
        SimpleTypeKind::Real { unit: Some(u), min: Some(m), .. } if u == "K" && *m == 0.0
    ));
    assert_eq!(
        md.type_definition("Mode").unwrap().description.as_deref(),
        Some("operating mode")
    );
}

#[test]
fn reads_variables_with_the_standards_defaults() {
    let md = ModelDescription::parse(SAMPLE).unwrap();
    assert_eq!(
        md.variables.len(),
        8,
        "annotation children are not variables"
    );

    let time = md.find("time").unwrap();
    assert_eq!(time.causality, Causality::Independent);
    assert_eq!(time.effective_initial(), None);

    let temp = md.find("temp").unwrap();
    assert_eq!(temp.causality, Causality::Output);
    assert_eq!(temp.variability, Variability::Continuous);
    assert_eq!(temp.initial, None);
    assert_eq!(temp.effective_initial(), Some(Initial::Calculated));
    assert_eq!(md.unit_of(temp), Some("K"), "unit from the declared type");
    assert!(
        matches!(temp.kind, VariableKind::Real { start: None, .. }),
        "annotation ignored"
    );

    let der = md.find("der(temp)").unwrap();
    assert_eq!(der.causality, Causality::Local);
    assert!(
        matches!(&der.kind, VariableKind::Real { derivative: Some(2), unit: Some(u), .. } if u == "K/s")
    );

    let mode = md.find("mode").unwrap();
    assert_eq!(mode.kind.base_type(), BaseType::Integer);
    assert!(
        matches!(&mode.kind, VariableKind::Enumeration { declared_type, start: Some(5), .. } if declared_type == "Mode")
    );
    assert_eq!(mode.effective_initial(), Some(Initial::Exact));

    let n = md.find("n").unwrap();
    assert_eq!(n.description.as_deref(), Some("count"));
    assert_eq!(n.initial, Some(Initial::Exact));
    assert!(matches!(
        n.kind,
        VariableKind::Integer {
            start: Some(-3),
            min: Some(-10),
            max: Some(10),
            ..
        }
    ));

    let on = md.find("on").unwrap();
    assert_eq!(on.value_reference, 1);
    assert!(matches!(
        on.kind,
        VariableKind::Boolean {
            start: Some(true),
            ..
        }
    ));
    assert_eq!(on.effective_initial(), Some(Initial::Exact));

    let label = md.find("label").unwrap();
    assert!(matches!(&label.kind, VariableKind::String { start: Some(s), .. } if s == "a <b>"));

    let v = md.find("v").unwrap();
    assert!(
        matches!(v.kind, VariableKind::Real { start: Some(s), min: Some(m), .. } if s == f64::INFINITY && m == -150.0)
    );
    assert!(md.find("nope").is_none());

    let outputs: Vec<&str> = md.output_variables().map(|v| v.name.as_str()).collect();
    assert_eq!(outputs, ["temp"]);
}

#[test]
fn reads_the_model_structure() {
    let md = ModelDescription::parse(SAMPLE).unwrap();
    assert_eq!(md.outputs.len(), 1);
    assert_eq!(md.outputs[0].index, 2);
    assert_eq!(md.outputs[0].dependencies, Some(vec![]));
    assert_eq!(md.derivatives[0].dependencies, Some(vec![2, 8]));
    assert_eq!(md.initial_unknowns.len(), 2);
    assert_eq!(md.initial_unknowns[0].dependencies, None);
    // Model Exchange: the state `temp` (index 1 in `variables`) and its derivative.
    assert_eq!(md.number_of_event_indicators, 1);
    assert_eq!(md.continuous_states(), [(1, 2)]);
    assert_eq!(md.model_exchange_identifier.as_deref(), Some("SampleME"));
}

#[test]
fn reads_the_checked_in_twr_plant_description() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../modelDescription/TwrPlant.xml"
    );
    let md = ModelDescription::from_file(std::path::Path::new(path)).unwrap();
    assert_eq!(md.model_identifier().unwrap(), "TwrPlant");
    let outputs: Vec<&str> = md.output_variables().map(|v| v.name.as_str()).collect();
    assert_eq!(
        outputs,
        [
            "x",
            "x_dot",
            "theta",
            "theta_dot",
            "phi",
            "phi_dot",
            "alpha",
            "alpha_dot",
            "z",
            "x_w",
            "z_w",
            "v_w",
            "E",
            "P_motor",
            "N",
            "F_t",
            "fallen",
            "lifted",
            "slipping",
            "omega_rel"
        ]
    );
    assert_eq!(md.outputs.len(), outputs.len());
    let terrain = md.find("terrain").unwrap();
    let items = md
        .enumeration_items(terrain.kind.declared_type().unwrap())
        .unwrap();
    let names: Vec<&str> = items.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["flat", "incline", "bump", "wavy", "table"]);
    assert_eq!(md.unit_of(md.find("T").unwrap()), Some("N.m"));
}

#[test]
fn errors_name_what_is_wrong() {
    let cases = [
        ("<a/>", "no <fmiModelDescription>"),
        (
            r#"<fmiModelDescription fmiVersion="1.0" modelName="m" guid="g"/>"#,
            "is neither 2.0 nor 3.0",
        ),
        (
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" guid="g"/>"#,
            "lacks the attribute instantiationToken",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m"/>"#,
            "lacks the attribute guid",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="1"/></ModelVariables></fmiModelDescription>"#,
            "variable \"a\" has no Real/Integer/Boolean/String/Enumeration element",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="x"><Real/></ScalarVariable></ModelVariables></fmiModelDescription>"#,
            "valueReference=\"x\"",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="1" causality="sideways"><Real/></ScalarVariable></ModelVariables></fmiModelDescription>"#,
            "unknown Causality \"sideways\"",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="1"><Enumeration declaredType="E"/></ScalarVariable></ModelVariables></fmiModelDescription>"#,
            "declaredType \"E\", which is not defined",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelStructure><Outputs>
               <Unknown index="1"/></Outputs></ModelStructure></fmiModelDescription>"#,
            "index 1 is outside 1..=0",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>"#,
            "the document ends inside <ModelVariables>",
        ),
        // An importer allocates numberOfEventIndicators values per evaluation.
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g" numberOfEventIndicators="1000000000000"/>"#,
            "numberOfEventIndicators=\"1000000000000\" is implausible",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="1"><Real/></ScalarVariable></ModelVariables>
               <ModelStructure><Derivatives><Unknown index="1"/></Derivatives></ModelStructure></fmiModelDescription>"#,
            "variable 1 has no valid `derivative` attribute",
        ),
        (
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables>
               <ScalarVariable name="a" valueReference="1"><Real derivative="9"/></ScalarVariable></ModelVariables>
               <ModelStructure><Derivatives><Unknown index="1"/></Derivatives></ModelStructure></fmiModelDescription>"#,
            "variable 1 has no valid `derivative` attribute",
        ),
    ];
    for (xml, expected) in cases {
        let err = ModelDescription::parse(xml).expect_err(xml);
        let text = format!("{err:#}");
        assert!(text.contains(expected), "{xml}\n  gave: {text}");
    }
    let md = ModelDescription::parse(
        r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"/>"#,
    )
    .unwrap();
    assert!(
        format!("{:#}", md.model_identifier().unwrap_err())
            .contains("does not support Co-Simulation")
    );
}

/// The FMI 3.0 reader on our checked-in 3.0 descriptions: every variable of the 2.0 twin
/// read back the same (value reference, name, causality, variability, type, start, unit),
/// `time` and the event indicators after them, and ModelStructure (named by value
/// reference in 3.0) resolved to the same 1-based indices as the 2.0 file's.
#[test]
fn reads_the_fmi3_descriptions_as_their_fmi2_twins() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../modelDescription");
    for id in [
        "TwrPlant",
        "TwrBaseline",
        "TwrGainScheduled",
        "TwrLfbc",
        "TwrPd",
    ] {
        let two = ModelDescription::from_file(&dir.join(format!("{id}.xml"))).unwrap();
        let three = ModelDescription::from_file(&dir.join(format!("fmi3/{id}.xml"))).unwrap();
        assert_eq!(three.fmi_version, "3.0");
        assert_ne!(three.guid, two.guid, "{id}: the token hashes the 3.0 text");
        assert_eq!(three.model_identifier().unwrap(), id);
        let n = two.variables.len();
        assert_eq!(&three.variables[..n], &two.variables[..], "{id}");
        let time = &three.variables[n];
        assert_eq!(
            (time.name.as_str(), time.value_reference, time.causality),
            ("time", n as u32, Causality::Independent)
        );
        assert_eq!(
            three.variables.len(),
            n + 1 + two.number_of_event_indicators
        );
        assert_eq!(
            three.number_of_event_indicators,
            two.number_of_event_indicators
        );
        assert_eq!(three.outputs, two.outputs, "{id}");
        assert_eq!(three.derivatives, two.derivatives, "{id}");
        assert_eq!(three.continuous_states(), two.continuous_states(), "{id}");
        // ... and `s`, the unit of `time`.
        for unit in &two.units {
            assert!(three.units.contains(unit), "{id}: {}", unit.name);
        }
        assert_eq!(three.type_definitions.len(), two.type_definitions.len());
        let initial: Vec<usize> = three.initial_unknowns.iter().map(|u| u.index).collect();
        for u in &two.initial_unknowns {
            assert!(
                initial.contains(&u.index),
                "{id}: initial unknown {}",
                u.index
            );
        }
        assert_eq!(
            three
                .co_simulation
                .as_ref()
                .unwrap()
                .can_get_and_set_fmu_state,
            two.co_simulation
                .as_ref()
                .unwrap()
                .can_get_and_set_fmu_state
        );
    }
}

#[test]
fn fmi3_variables_this_importer_cannot_access_are_refused_by_name() {
    let xml = |body: &str| {
        format!(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{{t}}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>{body}</ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
        )
    };
    let ok = ModelDescription::parse(&xml(
        r#"<Float64 name="x" valueReference="7" causality="output"/><String name="s" valueReference="2" causality="parameter" variability="fixed"><Start value="hi"/></String>"#,
    ))
    .unwrap();
    assert_eq!(ok.variables[0].kind.base_type(), BaseType::Real);
    assert_eq!(
        ok.variables[1].kind,
        VariableKind::String {
            declared_type: None,
            start: Some("hi".into())
        }
    );
    for (body, expected) in [
        (
            r#"<Float32 name="f" valueReference="1"/>"#,
            "variable \"f\" is a Float32",
        ),
        (
            r#"<Float64 name="a" valueReference="1"><Dimension start="3"/></Float64>"#,
            "array variables",
        ),
        (
            r#"<Float64 name="a" valueReference="1"/><Float64 name="b" valueReference="1"/>"#,
            "valueReference 1 is used twice",
        ),
        (
            r#"<Float64 name="a" valueReference="1" derivative="9"/>"#,
            "valueReference 9 names no variable",
        ),
    ] {
        let error = format!("{:#}", ModelDescription::parse(&xml(body)).unwrap_err());
        assert!(error.contains(expected), "{body}: {error}");
    }
}
