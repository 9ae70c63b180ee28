"""The viewer is safe by default: its own assets only, eyes by key, bounded uploads, no shared
state two tabs could corrupt, loopback hosts only."""

from __future__ import annotations

import http.client
import io
import json
import threading
from pathlib import Path
from urllib.parse import urlencode

import numpy as np
import pytest
from PIL import Image

import vrr
from vrr.optics.eyefile import read_eye_file
from vrr.viewer.app import static_dir
from vrr.viewer.encoding import display_pixels
from vrr.viewer.eyes import MAX_UPLOAD_BYTES
from vrr.viewer.state import ViewRequest

#: Contents that must never come back: the repository's pyproject and the system's users.
SECRETS = (b"[build-system]", b"root:x:", b"root:*:")

GOOD_EYE = b"""[wavefront]
pupil_diameter_mm = 5.0
coefficients_um = { "4" = 0.4, "12" = 0.05 }
"""


def _call(server, method: str, path: str, body=None, headers=None):
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=120)
    try:
        connection.request(method, path, body=body, headers=headers or {},
                           encode_chunked=body is not None and not isinstance(body, bytes))
        response = connection.getresponse()
        return response.status, response.read(), dict(response.getheaders())
    finally:
        connection.close()


def _get(server, path: str, **params):
    return _call(server, "GET", path + ("?" + urlencode(params) if params else ""))


def _traversals() -> list[str]:
    inside = Path(str(static_dir() / "viewer.js")).resolve()
    return [
        "/static/../pyproject.toml", "/static/../../pyproject.toml",
        "/static/../../../../../../etc/passwd", "/static/%2e%2e/%2e%2e/pyproject.toml",
        "/static/..%2f..%2fpyproject.toml", "/static/..%5c..%5cpyproject.toml",
        "/static//etc/passwd", "/static/%2fetc%2fpasswd", "//etc/passwd", "/../../etc/passwd",
        "/etc/passwd", f"/static/{inside}", f"/static/{inside.parent.parent / 'app.py'}",
        "/static/../app.py", "/static/%2e%2e/app.py",
    ]


@pytest.mark.parametrize("path", _traversals())
def test_paths_outside_the_assets_are_refused(server, path):
    status, body, _ = _call(server, "GET", path)
    assert status in (400, 404), (path, status)
    assert not any(secret in body for secret in SECRETS)
    assert b"import" not in body  # no Python source of the package either


def test_the_page_s_own_assets_are_served(server):
    for name in ("viewer.js", "viewer.css", "index.html"):
        status, body, _ = _get(server, f"/static/{name}")
        assert status == 200
        assert body == (static_dir() / name).read_bytes()


@pytest.mark.parametrize("eye", ["../../../../etc/passwd", "/etc/passwd", "preset:../emmetrope",
                                 "file:7", "upload:0000", "emmetrope"])
def test_eyes_are_named_by_key_never_by_path(server, tmp_path, eye):
    status, body, _ = _get(server, "/api/image", eye=eye, focus="inf")
    assert status == 404
    assert "unknown eye" in json.loads(body)["error"]


def test_a_valid_eye_file_given_as_a_path_is_not_read(server, tmp_path):
    path = tmp_path / "real.toml"
    path.write_bytes(GOOD_EYE)
    for eye in (str(path), f"file:{path}"):
        status, _, _ = _get(server, "/api/focus", eye=eye, x=1, y=1)
        assert status == 404


def test_uploads_over_the_limit_are_refused(server):
    big = b"#" * (MAX_UPLOAD_BYTES + 1)
    status, body, _ = _call(server, "POST", "/api/eye?filename=big.toml", body=big)
    assert status == 413 and str(MAX_UPLOAD_BYTES) in json.loads(body)["error"]
    # without a Content-Length (chunked), the body is cut off while it streams in
    chunks = iter([b"#" * 4096] * (MAX_UPLOAD_BYTES // 4096 + 2))
    status, _, _ = _call(server, "POST", "/api/eye?filename=big.toml", body=chunks)
    assert status == 413


def test_uploads_are_read_by_vrr_s_checked_reader(server, viewer, tmp_path):
    broken = b"[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { \"9999\" = 1 }\n"
    local = tmp_path / "broken.toml"
    local.write_bytes(broken)
    with pytest.raises(ValueError) as expected:
        read_eye_file(local)
    status, body, _ = _call(server, "POST", "/api/eye?filename=broken.toml", body=broken)
    assert status == 400
    assert json.loads(body)["error"] == str(expected.value).replace(str(local), "broken.toml")

    good = tmp_path / "good.toml"
    good.write_bytes(GOOD_EYE)
    status, body, _ = _call(server, "POST", "/api/eye?filename=good.toml", body=GOOD_EYE)
    assert status == 200
    key = json.loads(body)["key"]
    assert viewer.eyes.eye(key) == read_eye_file(good)
    status, _, headers = _get(server, "/api/image", eye=key, focus="2", quality="preview")
    assert status == 200 and headers["content-type"] == "image/png"


@pytest.mark.parametrize("name", ["eye.py", "eye", "../../../escape.sh", "a\x00b.toml", ""])
def test_upload_names_must_be_eye_files(server, name):
    status, body, _ = _call(server, "POST", "/api/eye?" + urlencode({"filename": name}),
                            body=GOOD_EYE)
    assert status == 400, name
    assert "eye file" in json.loads(body)["error"]


def test_an_upload_s_folders_in_its_name_are_dropped(server, tmp_path):
    status, body, _ = _call(server, "POST", "/api/eye?" + urlencode(
        {"filename": f"../../{tmp_path.name}/escaped.toml"}), body=GOOD_EYE)
    assert status == 200 and json.loads(body)["label"] == "escaped (uploaded)"
    assert not (tmp_path / "escaped.toml").exists()


def test_only_loopback_host_names_are_answered(server):
    status, _, _ = _call(server, "GET", "/api/info", headers={"Host": "evil.example"})
    assert status == 400
    status, _, _ = _call(server, "GET", "/api/info", headers={"Host": "localhost"})
    assert status == 200


def test_two_clients_at_once_get_exactly_their_own_images(server):
    asks = {
        "one": dict(eye="preset:emmetrope", focus="0.5", compositing="occlusion"),
        "two": dict(eye="preset:myope-2d", focus="inf", pupil="3", chromatic="retinal",
                    compositing="sum"),
    }
    alone = {client: _get(server, "/api/image", client=f"{client}-alone", **ask)[1]
             for client, ask in asks.items()}
    assert alone["one"] != alone["two"]
    results: dict[str, list] = {client: [] for client in asks}

    def tab(client: str) -> None:
        for number in range(1, 5):
            results[client].append(_get(server, "/api/image", client=client,
                                        request=number, **asks[client]))

    threads = [threading.Thread(target=tab, args=(client,)) for client in asks]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=300)
    for client, answers in results.items():
        assert [status for status, _, _ in answers] == [200] * 4
        assert all(body == alone[client] for _, body, _ in answers), client


def test_downloads_are_the_frame_shown(server, viewer, tmp_path):
    ask = dict(eye="preset:emmetrope", focus="0.5", compositing="occlusion")
    linear = viewer.image(ViewRequest.from_query(ask))
    status, body, headers = _get(server, "/api/download", format="png", **ask)
    assert status == 200 and "attachment" in headers["content-disposition"]
    shown = np.asarray(Image.open(io.BytesIO(body)).convert("RGB"))
    np.testing.assert_array_equal(shown, display_pixels(linear)[0])
    status, body, headers = _get(server, "/api/download", format="exr", **ask)
    assert status == 200 and headers["content-disposition"].endswith('.exr"')
    path = tmp_path / "download.exr"
    path.write_bytes(body)
    rgb, depth = vrr.read_exr(path)
    np.testing.assert_array_equal(rgb, linear)
    np.testing.assert_array_equal(depth, viewer.source.depth_m)
    status, _, _ = _get(server, "/api/download", format="../../etc/passwd", **ask)
    assert status == 400
