//! Write → read round trips for every format: world joint positions must agree within 0.1 mm
//! at every frame.

mod common;

use common::*;
use gaitcap_exporters::bvh::{self, BvhOptions, BvhUnits};
use glam::{DQuat, Vec3};

fn bvh_roundtrip(units: BvhUnits) {
    let skeleton = walker_skeleton();
    let motion = walker_motion(&skeleton, (20..45).collect());
    let options = BvhOptions { units };
    let mut file = Vec::new();
    bvh::write(&mut file, &skeleton, &motion, &options).unwrap();
    let (read_skeleton, read_motion) = bvh::read_with(&file[..], &options).unwrap();

    assert_eq!(read_motion.frame_count(), motion.frame_count());
    assert!((read_motion.fps - 30.0).abs() < 1e-6);
    for f in 0..motion.frame_count() {
        assert_same_pose(
            (&skeleton, &motion, f),
            (&read_skeleton, &read_motion, f),
            &format!("{units:?} frame {f}"),
        );
        // Leaf tips (End Sites) land where the skeleton's tips do.
        let world = skeleton.world_transforms(&motion, f);
        let read_world = read_skeleton.world_transforms(&read_motion, f);
        for leaf in ["LeftToe", "RightToe", "Head", "LeftForeArm"] {
            let (i, j) = (
                skeleton.find(leaf).unwrap(),
                read_skeleton.find(leaf).unwrap(),
            );
            let expected = world[i].transform_point3(skeleton.tip(i));
            let got = read_world[j].transform_point3(read_skeleton.joints()[j].tip_m.unwrap());
            assert!(
                (expected - got).length() < TOLERANCE_M,
                "{leaf} tip at frame {f}"
            );
        }
    }
    // The reader's skeleton is depth first, so it differs in order from ours: check one case.
    assert_eq!(read_skeleton.joints()[1].name, "LeftUpLeg");
    assert_eq!(read_skeleton.joints()[2].name, "LeftLeg");

    cross_check_with_bvh_anim(&file, &read_skeleton, &read_motion, units.per_metre());
}

/// `bvh_anim` (a test-only dependency) parses our file the same way our reader does.
fn cross_check_with_bvh_anim(
    file: &[u8],
    skeleton: &gaitcap_exporters::Skeleton,
    motion: &gaitcap_exporters::Motion,
    per_metre: f64,
) {
    let parsed = bvh_anim::from_bytes(file).expect("bvh_anim parses our BVH");
    let joints: Vec<_> = parsed.joints().collect();
    assert_eq!(joints.len(), skeleton.len());
    assert!((parsed.frame_time().as_secs_f64() - 1.0 / motion.fps).abs() < 1e-6);
    for (j, ours) in joints.iter().zip(skeleton.joints()) {
        let d = j.data();
        assert_eq!(d.name().to_string(), ours.name);
        let parent_name = d
            .parent_index()
            .map(|p| joints[p].data().name().to_string());
        assert_eq!(
            parent_name,
            ours.parent.map(|p| skeleton.joints()[p].name.clone())
        );
        let o = d.offset();
        let offset = Vec3::new(o.x, o.y, o.z) / per_metre as f32;
        if ours.parent.is_some() {
            assert!((offset - ours.offset_m).length() < 1e-6, "{}", ours.name);
        }
    }
    for (f, frame) in parsed.frames().enumerate() {
        for (i, j) in joints.iter().enumerate() {
            let mut q = DQuat::IDENTITY;
            for ch in j.data().channels() {
                let v = f64::from(*frame.get(ch).unwrap()).to_radians();
                use bvh_anim::ChannelType::*;
                q *= match ch.channel_type() {
                    RotationX => DQuat::from_rotation_x(v),
                    RotationY => DQuat::from_rotation_y(v),
                    RotationZ => DQuat::from_rotation_z(v),
                    _ => DQuat::IDENTITY,
                };
            }
            let ours = motion.frame_rotations(f)[i];
            let dot = q.x * f64::from(ours.x)
                + q.y * f64::from(ours.y)
                + q.z * f64::from(ours.z)
                + q.w * f64::from(ours.w);
            assert!(
                dot.abs() > 1.0 - 1e-6,
                "frame {f} joint {i}: {q:?} vs {ours:?}"
            );
        }
    }
}

#[test]
fn bvh_roundtrip_centimetres() {
    bvh_roundtrip(BvhUnits::Centimetres);
}

#[test]
fn bvh_roundtrip_metres() {
    bvh_roundtrip(BvhUnits::Metres);
}

#[test]
fn bvh_of_a_gappy_motion_after_to_contiguous() {
    let skeleton = walker_skeleton();
    let motion = walker_motion(&skeleton, gappy_indices());
    let mut file = Vec::new();
    assert!(bvh::write(&mut file, &skeleton, &motion, &BvhOptions::default()).is_err());
    let contiguous = motion.to_contiguous();
    bvh::write(&mut file, &skeleton, &contiguous, &BvhOptions::default()).unwrap();
    let (s, m) = bvh::read(&file[..]).unwrap();
    assert_eq!(m.frame_count(), 15);
    // Captured frames come back exactly; motion frame k of the BVH is source frame 3 + k.
    for (f, &index) in motion.frame_indices.iter().enumerate() {
        assert_same_pose(
            (&skeleton, &motion, f),
            (&s, &m, (index - 3) as usize),
            &format!("source frame {index}"),
        );
    }
}

mod gltf_tests {
    use super::*;
    use gaitcap_exporters::gltf::{self, GltfOptions};
    use gaitcap_exporters::Projection;
    use glam::{Mat4, Quat};
    use serde_json::Value;

    fn floats(json: &Value, bin: &[u8], accessor: usize) -> Vec<f32> {
        let a = &json["accessors"][accessor];
        let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        assert!(view.get("byteStride").is_none());
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let width = match a["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT4" => 16,
            t => panic!("{t}"),
        };
        assert_eq!(a["componentType"], 5126);
        let n = a["count"].as_u64().unwrap() as usize * width;
        bin[start..start + 4 * n]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    fn roundtrip(binary: bool, projection: Projection) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir
            .path()
            .join(if binary { "walk.glb" } else { "walk.gltf" });
        let skeleton = walker_skeleton();
        let motion = walker_motion(&skeleton, gappy_indices());
        let camera = side_camera(projection);
        let options = GltfOptions {
            binary,
            ..GltfOptions::default()
        };
        gltf::write(&path, &skeleton, &motion, Some(&camera), &options).unwrap();
        if !binary {
            assert!(dir.path().join("walk.bin").exists());
        }

        let import = gltf::read(&path).unwrap();
        let (s, m) = (&import.skeleton, &import.motion);
        assert_eq!(m.frame_indices, motion.frame_indices);
        assert_eq!(m.fps, motion.fps);
        for f in 0..motion.frame_count() {
            assert_same_pose(
                (&skeleton, &motion, f),
                (s, m, f),
                &format!("glTF binary={binary} frame {f}"),
            );
        }
        // Metadata survives.
        assert_eq!(m.events, motion.events);
        assert_eq!(m.extras, motion.extras);
        assert_eq!(m.confidence, motion.confidence);
        assert_eq!(import.camera, Some(camera));
        let mesh = import.mesh.unwrap();
        assert_eq!(mesh.name.as_deref(), Some("stick_figure"));
        assert_eq!(mesh.vertex_count % 8, 0);
        assert_eq!(mesh.triangle_count, mesh.vertex_count / 8 * 12);

        // Blender-friendly: every joint with one child points its +Y at it.
        let rest = s.rest_world();
        for (i, _) in s.joints().iter().enumerate() {
            let children = s.children(i);
            if children.len() == 1 {
                let c = children[0];
                let towards =
                    (Vec3::from(rest[c].translation) - Vec3::from(rest[i].translation)).normalize();
                let y = rest[i].transform_vector3(Vec3::Y).normalize();
                assert!(
                    y.dot(towards) > 1.0 - 1e-5,
                    "joint {} +Y {y:?} vs {towards:?}",
                    s.joints()[i].name
                );
            }
        }
    }

    #[test]
    fn gltf_json_and_bin() {
        roundtrip(
            false,
            Projection::Orthographic {
                metres_per_pixel: 0.005,
            },
        );
    }

    #[test]
    fn glb() {
        roundtrip(true, Projection::Pinhole { focal_px: 800.0 });
    }

    /// The document itself: validator requirements from docs/formats.md 2.1.
    #[test]
    fn document_structure() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("walk.gltf");
        let skeleton = walker_skeleton();
        let motion = walker_motion(&skeleton, gappy_indices());
        let camera = side_camera(Projection::Orthographic {
            metres_per_pixel: 0.005,
        });
        gltf::write(
            &path,
            &skeleton,
            &motion,
            Some(&camera),
            &GltfOptions::default(),
        )
        .unwrap();
        let json: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let bin = std::fs::read(dir.path().join("walk.bin")).unwrap();
        assert_eq!(json["buffers"][0]["uri"], "walk.bin");
        assert_eq!(
            json["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
            bin.len()
        );

        // Camera: orthographic half extents from metres_per_pixel and image size.
        let cam = &json["cameras"][0]["orthographic"];
        assert_eq!(cam["xmag"].as_f64().unwrap() as f32, 1.6);
        assert_eq!(cam["ymag"].as_f64().unwrap() as f32, 0.9);

        // Skinned mesh node at the scene root with no transform.
        let nodes = json["nodes"].as_array().unwrap();
        let mesh_node = nodes.iter().position(|n| n.get("mesh").is_some()).unwrap();
        assert!(["translation", "rotation", "scale", "matrix"]
            .iter()
            .all(|k| nodes[mesh_node].get(*k).is_none()));
        let scene_nodes: Vec<u64> = json["scenes"][0]["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert!(scene_nodes.contains(&(mesh_node as u64)) && scene_nodes.contains(&0));

        // POSITION bounds, normalised weights.
        let prim = &json["meshes"][0]["primitives"][0];
        let pos = prim["attributes"]["POSITION"].as_u64().unwrap() as usize;
        assert!(
            json["accessors"][pos]["min"].is_array() && json["accessors"][pos]["max"].is_array()
        );
        let weights = floats(
            &json,
            &bin,
            prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize,
        );
        assert!(weights
            .chunks_exact(4)
            .all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-6));

        // Inverse bind matrices invert the rest world transforms of the joint nodes.
        let import = gltf::read(&path).unwrap();
        let rest = import.skeleton.rest_world();
        let ibm = floats(
            &json,
            &bin,
            json["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize,
        );
        for (k, m) in ibm.chunks_exact(16).enumerate() {
            let product = Mat4::from_cols_slice(m) * Mat4::from(rest[k]);
            assert!(
                product.abs_diff_eq(Mat4::IDENTITY, 1e-5),
                "joint {k}: {product:?}"
            );
        }

        // Animation: time = frame_index / fps with bounds; unit quaternions; no duplicate targets.
        let animation = &json["animations"][0];
        let input = animation["samplers"][0]["input"].as_u64().unwrap() as usize;
        let times = floats(&json, &bin, input);
        let expected: Vec<f32> = motion
            .frame_indices
            .iter()
            .map(|&i| (i as f64 / 30.0) as f32)
            .collect();
        assert_eq!(times, expected);
        assert_eq!(
            json["accessors"][input]["min"][0].as_f64().unwrap() as f32,
            expected[0]
        );
        assert_eq!(
            json["accessors"][input]["max"][0].as_f64().unwrap() as f32,
            *expected.last().unwrap()
        );
        let channels = animation["channels"].as_array().unwrap();
        assert_eq!(channels.len(), skeleton.len() + 1);
        let mut targets: Vec<(u64, String)> = channels
            .iter()
            .map(|c| {
                (
                    c["target"]["node"].as_u64().unwrap(),
                    c["target"]["path"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        targets.sort();
        targets.dedup();
        assert_eq!(targets.len(), channels.len());
        for sampler in animation["samplers"].as_array().unwrap() {
            let out = sampler["output"].as_u64().unwrap() as usize;
            if json["accessors"][out]["type"] == "VEC4" {
                let q = floats(&json, &bin, out);
                for (k, c) in q.chunks_exact(4).enumerate() {
                    let n = Quat::from_slice(c).length();
                    assert!((n - 1.0).abs() < 1e-6, "|q| = {n}");
                    if k > 0 {
                        assert!(
                            Quat::from_slice(c).dot(Quat::from_slice(&q[4 * k - 4..4 * k])) >= 0.0
                        );
                    }
                }
            }
        }
        let extras = &animation["extras"]["gaitcap"];
        assert_eq!(extras["frame_indices"][2], 5);
        assert_eq!(
            extras["confidence"].as_array().unwrap().len(),
            motion.frame_count()
        );
        assert_eq!(extras["events"][0]["kind"], "heel_strike");
        assert_eq!(extras["extras"]["arms"], "synthesised");
    }

    #[test]
    fn unaligned_bones_and_no_mesh_still_roundtrip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plain.glb");
        let skeleton = walker_skeleton();
        let motion = walker_motion(&skeleton, vec![0, 5]);
        let options = GltfOptions {
            align_bones: false,
            stick_figure: false,
            ..GltfOptions::for_path(&path)
        };
        assert!(options.binary);
        gltf::write(&path, &skeleton, &motion, None, &options).unwrap();
        let import = gltf::read(&path).unwrap();
        assert!(import.mesh.is_none() && import.camera.is_none());
        // Without alignment the node frames are ours, so even rotations agree.
        for (a, b) in motion.rotations.iter().zip(&import.motion.rotations) {
            assert!(a.dot(*b).abs() > 1.0 - 1e-6);
        }
        for f in 0..2 {
            assert_same_pose(
                (&skeleton, &motion, f),
                (&import.skeleton, &import.motion, f),
                "unaligned",
            );
        }
    }

    #[test]
    fn writer_and_reader_errors() {
        let dir = tempfile::tempdir().unwrap();
        let skeleton = walker_skeleton();
        let motion = walker_motion(&skeleton, vec![1, 2]);
        let err = gltf::write(
            dir.path().join("x.glb"),
            &skeleton,
            &motion,
            None,
            &GltfOptions::default(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("binary"), "{err}");
        let empty = gaitcap_exporters::Motion::default();
        assert!(gltf::write(
            dir.path().join("x.gltf"),
            &skeleton,
            &empty,
            None,
            &GltfOptions::default()
        )
        .is_err());
        let missing = gltf::read(dir.path().join("nope.gltf")).unwrap_err();
        assert!(missing.to_string().contains("nope.gltf"));
        std::fs::write(dir.path().join("junk.gltf"), b"{ not json").unwrap();
        assert!(gltf::read(dir.path().join("junk.gltf")).is_err());
        // A valid glTF without a skin.
        std::fs::write(
            dir.path().join("noskin.gltf"),
            br#"{"asset":{"version":"2.0"},"nodes":[{"name":"a"}]}"#,
        )
        .unwrap();
        let err = gltf::read(dir.path().join("noskin.gltf")).unwrap_err();
        assert!(err.to_string().contains("no skin"), "{err}");
        // A truncated .bin is reported, not a panic.
        let path = dir.path().join("t.gltf");
        gltf::write(&path, &skeleton, &motion, None, &GltfOptions::default()).unwrap();
        std::fs::write(dir.path().join("t.bin"), [0u8; 16]).unwrap();
        let err = gltf::read(&path).unwrap_err();
        assert!(err.to_string().contains("byteLength"), "{err}");
    }
}

mod usd_tests {
    use super::*;
    use gaitcap_exporters::usd::{self, UsdOptions};
    use gaitcap_exporters::Projection;
    use glam::{DMat4, DQuat, DVec3};
    use usda::{attribute, numbers, row_major, samples};

    #[test]
    fn usd_samples_reproduce_world_positions() {
        let skeleton = walker_skeleton();
        let motion = walker_motion(&skeleton, gappy_indices());
        let camera = side_camera(Projection::Orthographic {
            metres_per_pixel: 0.005,
        });
        let mut out = Vec::new();
        usd::write(
            &mut out,
            &skeleton,
            &motion,
            Some(&camera),
            &UsdOptions::default(),
        )
        .unwrap();
        let usda = String::from_utf8(out).unwrap();

        // Stage metadata.
        assert!(usda.starts_with("#usda 1.0\n"));
        assert_eq!(attribute(&usda, "metersPerUnit"), "1");
        assert_eq!(attribute(&usda, "upAxis"), "\"Y\"");
        assert_eq!(attribute(&usda, "timeCodesPerSecond"), "30");
        assert_eq!(attribute(&usda, "startTimeCode"), "3");
        assert_eq!(attribute(&usda, "endTimeCode"), "17");
        assert_eq!(attribute(&usda, "defaultPrim"), "\"Walker\"");
        assert_eq!(attribute(&usda, "int[] heelStrikeLeft"), "[4]");
        assert_eq!(attribute(&usda, "int[] toeOffRight"), "[11]");
        assert!(attribute(&usda, "string extras").contains(r#"\"arms\":\"synthesised\""#));

        // Joint paths encode the hierarchy.
        let joints = attribute(&usda, "uniform token[] joints");
        assert!(
            joints.contains("\"Hips/Spine/Chest/LeftArm/LeftForeArm\""),
            "{joints}"
        );
        let n = skeleton.len();

        // bindTransforms are the rest world transforms of restTransforms.
        let rest = numbers(attribute(&usda, "uniform matrix4d[] restTransforms"));
        let bind = numbers(attribute(&usda, "uniform matrix4d[] bindTransforms"));
        assert_eq!(rest.len(), 16 * n);
        let mut world: Vec<DMat4> = Vec::new();
        for (i, joint) in skeleton.joints().iter().enumerate() {
            let local = row_major(&rest[16 * i..16 * i + 16]);
            let w = joint.parent.map_or(local, |p| world[p] * local);
            assert!(w.abs_diff_eq(row_major(&bind[16 * i..16 * i + 16]), 1e-6));
            world.push(w);
        }

        let translations = samples(&usda, "float3[] translations");
        let rotations = samples(&usda, "quatf[] rotations");
        let scales = samples(&usda, "half3[] scales");
        let confidence = samples(&usda, "custom float[] gaitcap:confidence");
        let times: Vec<u32> = translations.iter().map(|s| s.0).collect();
        assert_eq!(times, motion.frame_indices);
        assert_eq!(scales.len(), times.len());
        assert!(scales
            .iter()
            .all(|(_, v)| v.len() == 3 * n && v.iter().all(|&x| x == 1.0)));
        for f in 0..motion.frame_count() {
            let t = &translations[f].1;
            let q = &rotations[f].1;
            let mut world: Vec<DMat4> = Vec::new();
            for (i, joint) in skeleton.joints().iter().enumerate() {
                let rotation = DQuat::from_xyzw(q[4 * i + 1], q[4 * i + 2], q[4 * i + 3], q[4 * i]);
                assert!((rotation.length() - 1.0).abs() < 1e-6);
                let local = DMat4::from_rotation_translation(
                    rotation,
                    DVec3::from_slice(&t[3 * i..3 * i + 3]),
                );
                world.push(joint.parent.map_or(local, |p| world[p] * local));
            }
            let expected = skeleton.world_positions(&motion, f);
            for i in 0..n {
                let got = world[i].w_axis.truncate().as_vec3();
                assert!(
                    (got - expected[i]).length() < TOLERANCE_M,
                    "frame {f} joint {i}: {got:?} vs {:?}",
                    expected[i]
                );
            }
            let c: Vec<f32> = confidence[f].1.iter().map(|&v| v as f32).collect();
            assert_eq!(Some(&c[..]), motion.frame_confidence(f));
        }

        // Camera: orthographic apertures in tenths of a metre (640 px × 5 mm = 3.2 m → 32).
        assert_eq!(attribute(&usda, "float horizontalAperture"), "32");
        assert_eq!(attribute(&usda, "float verticalAperture"), "18");
        assert_eq!(attribute(&usda, "token projection"), "\"orthographic\"");
        assert_eq!(
            attribute(&usda, "double3 xformOp:translate"),
            "(0.4, 0.9, 6)"
        );

        // Skinned mesh: one joint index and weight per vertex.
        let points = numbers(attribute(&usda, "point3f[] points"));
        let indices = numbers(attribute(&usda, "int[] primvars:skel:jointIndices"));
        let weights = numbers(attribute(&usda, "float[] primvars:skel:jointWeights"));
        assert_eq!(points.len(), 3 * indices.len());
        assert_eq!(weights.len(), indices.len());
        assert!(indices.iter().all(|&j| j >= 0.0 && (j as usize) < n));
        assert!(usda.contains("rel skel:skeleton = </Walker/Skel>"));
        assert!(usda.contains("rel skel:animationSource = </Walker/Skel/Anim>"));
    }

    #[test]
    fn usd_perspective_camera_and_sanitised_names() {
        let skeleton = gaitcap_exporters::Skeleton::new(vec![
            gaitcap_exporters::Joint::new("mixamorig:Hips", None, Vec3::new(0.0, 1.0, 0.0)),
            gaitcap_exporters::Joint::new("mixamorig:Spine", Some(0), Vec3::new(0.0, 0.2, 0.0)),
        ])
        .unwrap();
        let motion = gaitcap_exporters::Motion::rest(&skeleton, 25.0, 0);
        let camera = side_camera(Projection::Pinhole { focal_px: 800.0 });
        let mut out = Vec::new();
        let options = UsdOptions {
            stick_figure: false,
            ..UsdOptions::default()
        };
        usd::write(&mut out, &skeleton, &motion, Some(&camera), &options).unwrap();
        let usda = String::from_utf8(out).unwrap();
        assert!(usda.contains(
            r#"uniform token[] joints = ["mixamorig_Hips", "mixamorig_Hips/mixamorig_Spine"]"#
        ));
        assert!(
            usda.contains(r#"uniform token[] jointNames = ["mixamorig:Hips", "mixamorig:Spine"]"#)
        );
        assert!(!usda.contains("def Mesh") && !usda.contains("gaitcap:confidence"));
        // 36 mm filmback: focal 800 px of 640 px → 0.45 (tenths of a metre).
        assert_eq!(attribute(&usda, "float focalLength"), "0.45");
        assert_eq!(attribute(&usda, "float horizontalAperture"), "0.36");
        assert_eq!(attribute(&usda, "float verticalAperture"), "0.2025");
        let empty = gaitcap_exporters::Motion::default();
        assert!(usd::write(&mut Vec::new(), &skeleton, &empty, None, &options).is_err());
    }
}
