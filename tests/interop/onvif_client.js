// Interop check: the npm `onvif` package (written by others) against icewatch-camsim.
// usage: node onvif_client.js <device service URL> <user> <password> <target x> <target y> <zoom>
// Connects, reads the profiles, the stream URI and the PTZ status, moves the camera to the
// target (generic space), waits for IDLE, and prints one JSON line with what it saw.
'use strict';
const onvif = require('onvif');

const [url, user, pass, tx, ty, tz] = process.argv.slice(2);
if (!url || !user || pass === undefined || tz === undefined) {
  console.error('usage: node onvif_client.js URL USER PASSWORD X Y ZOOM');
  process.exit(2);
}
const u = new URL(url);
const fail = (what, err) => {
  console.log(JSON.stringify({ ok: false, step: what, error: String(err && err.message || err) }));
  process.exit(1);
};
setTimeout(() => fail('overall', 'timed out after 30 s'), 30000).unref();

const cam = new onvif.Cam({
  hostname: u.hostname, port: Number(u.port), path: u.pathname,
  username: user, password: pass, timeout: 10000, autoconnect: false,
});
const out = { ok: false };
const waitIdle = (deadline, done) => {
  cam.getStatus({}, (err, status) => {
    if (err) return fail('getStatus (after move)', err);
    if (status.moveStatus && JSON.stringify(status.moveStatus).includes('MOVING') &&
        Date.now() < deadline) {
      return setTimeout(() => waitIdle(deadline, done), 200);
    }
    done(status);
  });
};
cam.connect((err) => {
  if (err) return fail('connect', err);
  out.profiles = (cam.profiles || []).map((p) => p.$.token);
  out.active_profile = cam.activeSource && cam.activeSource.profileToken;
  out.resolution = cam.activeSource && [cam.activeSource.width, cam.activeSource.height];
  cam.getStreamUri({ protocol: 'RTSP' }, (err, stream) => {
    if (err) return fail('getStreamUri', err);
    out.stream_uri = stream.uri;
    cam.getStatus({}, (err, before) => {
      if (err) return fail('getStatus', err);
      out.before = before.position;
      out.utc_time = before.utcTime;
      cam.absoluteMove({ x: Number(tx), y: Number(ty), zoom: Number(tz) }, (err) => {
        if (err) return fail('absoluteMove', err);
        waitIdle(Date.now() + 20000, (after) => {
          out.after = after.position;
          out.move_status = after.moveStatus;
          out.ok = true;
          console.log(JSON.stringify(out));
          process.exit(0);
        });
      });
    });
  });
});
