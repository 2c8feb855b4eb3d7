#!/usr/bin/python3
"""Geo anchoring end to end with the real program: `simulate` and `run` with an origin write
KML and GeoJSON that parse back (xml.etree, json), hold the documents' required elements,
coordinates as lon,lat,h in both formats, and positions equal to an independent local-tangent-
plane conversion of the run's own north/east columns. Skipped when build/wheelslam is absent."""

import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

import numpy as np

import support
from support import wio

KML = "{http://www.opengis.net/kml/2.2}"
ORIGIN = (30.528, 114.357, 23.0, 12.5)  # latitude, longitude [deg], height [m], heading [deg]


def enu_to_geodetic(north, east, origin=ORIGIN):
    """Independent of the program's iteration: local frame -> ENU (heading rotation) -> ECEF ->
    geodetic by Bowring's closed form (1976), ~1e-11 deg near the surface."""
    lat0, lon0, h0, heading = origin
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2 - f)
    b = a * (1 - f)
    ep2 = e2 / (1 - e2)
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    e = np.asarray(north) * s + np.asarray(east) * c
    n = np.asarray(north) * c - np.asarray(east) * s
    phi, lam = math.radians(lat0), math.radians(lon0)
    big_n = a / math.sqrt(1 - e2 * math.sin(phi) ** 2)
    x0 = (big_n + h0) * math.cos(phi) * math.cos(lam)
    y0 = (big_n + h0) * math.cos(phi) * math.sin(lam)
    z0 = (big_n * (1 - e2) + h0) * math.sin(phi)
    x = x0 - math.sin(lam) * e - math.sin(phi) * math.cos(lam) * n
    y = y0 + math.cos(lam) * e - math.sin(phi) * math.sin(lam) * n
    z = z0 + math.cos(phi) * n
    p = np.hypot(x, y)
    theta = np.arctan2(z * a, p * b)
    lat = np.arctan2(z + ep2 * b * np.sin(theta) ** 3, p - e2 * a * np.cos(theta) ** 3)
    lon = np.arctan2(y, x)
    nn = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    h = p / np.cos(lat) - nn
    return np.degrees(lat), np.degrees(lon), h


def kml_coordinates(text):
    return np.array([[float(v) for v in item.split(",")] for item in text.split()])


@unittest.skipUnless(os.access(support.EXE, os.X_OK), f"{support.EXE} not built")
class GeoExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="wheelslam_geo_")
        lat, lon, h, heading = ORIGIN
        origin = [f"origin.latitude_deg={lat}", f"origin.longitude_deg={lon}",
                  f"origin.height_m={h}", f"origin.heading_deg={heading}"]
        cls.sim = os.path.join(cls.dir, "sim")
        cls.run_dir = os.path.join(cls.dir, "run")
        sets = sum((["--set", o] for o in origin + ["plan.laps=2"]), [])
        done = subprocess.run([support.EXE, "simulate", "--scenario", "default", "--output",
                               cls.sim, "--seed", "4"] + sets, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        sets = sum((["--set", "input." + o] for o in origin), [])
        done = subprocess.run([support.EXE, "run", "--quiet", "--config",
                               os.path.join(support.SOURCE_DIR, "config", "default.yaml"),
                               "--input", os.path.join(cls.sim, "dr.bin"), "--output", cls.run_dir,
                               "--particles", "20"] + sets, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def check_kml_schema(self, path):
        root = ET.parse(path).getroot()
        self.assertEqual(root.tag, KML + "kml")
        document = root.find(KML + "Document")
        self.assertIsNotNone(document)
        self.assertTrue(document.find(KML + "name").text)
        styles = {s.get("id") for s in document.findall(KML + "Style")}
        for style_id in styles:
            self.assertRegex(style_id, r"^[A-Za-z_][A-Za-z0-9_.-]*$")  # an XML NCName
        tracks = {}
        for placemark in document.iter(KML + "Placemark"):
            self.assertIsNotNone(placemark.find(KML + "name"))
            url = placemark.find(KML + "styleUrl").text
            self.assertIn(url[1:], styles)
            line = placemark.find(KML + "LineString")
            polygon = placemark.find(KML + "Polygon")
            self.assertTrue((line is None) != (polygon is None))
            if line is not None:
                self.assertEqual(line.find(KML + "altitudeMode").text, "clampToGround")
                tracks[placemark.find(KML + "name").text] = kml_coordinates(
                    line.find(KML + "coordinates").text)
            else:
                ring = polygon.find(f"{KML}outerBoundaryIs/{KML}LinearRing/{KML}coordinates")
                points = kml_coordinates(ring.text)
                self.assertEqual(points.shape, (5, 3))
                np.testing.assert_array_equal(points[0], points[-1])  # closed
        return root, tracks

    def check_lon_lat(self, points, north, east):
        lat, lon, h = enu_to_geodetic(north, east)
        self.assertEqual(points.shape[1], 3)
        # lon first: the origin's longitude (114) is far from its latitude (30).
        np.testing.assert_allclose(points[:, 0], lon, atol=2e-9)
        np.testing.assert_allclose(points[:, 1], lat, atol=2e-9)
        np.testing.assert_allclose(points[:, 2], h, atol=2e-3)

    def test_run_kml_holds_every_trajectory_in_place(self):
        _, tracks = self.check_kml_schema(os.path.join(self.run_dir, "trajectories.kml"))
        trajectories = wio.read_run_trajectories(self.run_dir)
        self.assertEqual(set(tracks), set(trajectories))
        for name, t in trajectories.items():
            self.check_lon_lat(tracks[name], t.north, t.east)
        # The start is the origin itself.
        np.testing.assert_allclose(tracks["dr"][0], [ORIGIN[1], ORIGIN[0], ORIGIN[2]], atol=1e-9)

    def test_run_geojson_tracks_and_terrain_cells(self):
        with open(os.path.join(self.run_dir, "trajectories.geojson")) as stream:
            tracks = json.load(stream)
        self.assertEqual(tracks["type"], "FeatureCollection")
        trajectories = wio.read_run_trajectories(self.run_dir)
        names = []
        for feature in tracks["features"]:
            self.assertEqual(feature["type"], "Feature")
            self.assertEqual(feature["geometry"]["type"], "LineString")
            name = feature["properties"]["name"]
            names.append(name)
            t = trajectories[name]
            self.check_lon_lat(np.array(feature["geometry"]["coordinates"]), t.north, t.east)
        self.assertEqual(sorted(names), sorted(trajectories))
        with open(os.path.join(self.run_dir, "terrain_map.geojson")) as stream:
            cells = json.load(stream)
        terrain = wio.read_terrain_map(os.path.join(self.run_dir, "terrain_map.csv"))
        self.assertEqual(len(cells["features"]), terrain.get("bank").size)
        for k in range(0, len(cells["features"]), 97):
            feature = cells["features"][k]
            self.assertEqual(feature["geometry"]["type"], "Polygon")
            ring = np.array(feature["geometry"]["coordinates"][0])
            self.assertEqual(ring.shape, (5, 3))
            np.testing.assert_array_equal(ring[0], ring[-1])
            # RFC 7946: exterior rings counter-clockwise (positive shoelace area in lon/lat).
            area = 0.5 * np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
            self.assertGreater(area, 0.0)
            # The ring's centre is the cell's centre.
            cn, ce = terrain.get("center_north")[k], terrain.get("center_east")[k]
            lat, lon, _ = enu_to_geodetic([cn], [ce])
            np.testing.assert_allclose(ring[:4, 0].mean(), lon[0], atol=1e-9)
            np.testing.assert_allclose(ring[:4, 1].mean(), lat[0], atol=1e-9)
            self.assertAlmostEqual(feature["properties"]["bank_rad"], terrain.get("bank")[k],
                                   places=9)
            self.assertRegex(feature["properties"]["fill"], r"^#[0-9a-f]{6}$")

    def test_simulate_writes_the_ground_truth_on_the_earth(self):
        _, tracks = self.check_kml_schema(os.path.join(self.sim, "ground_truth.kml"))
        truth = wio.read_ground_truth(os.path.join(self.sim, "ground_truth.csv")).trajectory
        self.check_lon_lat(tracks["ground truth"], truth.north, truth.east)
        with open(os.path.join(self.sim, "ground_truth.geojson")) as stream:
            feature = json.load(stream)["features"][0]
        self.check_lon_lat(np.array(feature["geometry"]["coordinates"]), truth.north, truth.east)
        # ground_truth.tum holds the same poses (ENU).
        tum = wio.read_ground_truth(os.path.join(self.sim, "ground_truth.tum")).trajectory
        np.testing.assert_allclose(tum.north, truth.north, atol=1e-6)
        np.testing.assert_allclose(tum.east, truth.east, atol=1e-6)
        np.testing.assert_allclose(wio.wrap_angle(tum.heading - truth.heading), 0, atol=1e-9)


if __name__ == "__main__":
    unittest.main()
