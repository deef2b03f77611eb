// The live page: one self-contained HTML document (no external scripts, styles or fonts).
#include "azimuth/live/server.hpp"

namespace azimuth::live {

const std::string& livePage() {
  static const std::string kPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Azimuth live</title>
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#f4f5f7;color:#222}
header{padding:8px 16px;background:#1f2d3d;color:#fff;display:flex;gap:24px;flex-wrap:wrap}
header b{font-weight:600} .bad{color:#ff8a80} .ok{color:#b9f6ca}
main{display:grid;grid-template-columns:420px 240px 240px;gap:16px;padding:16px}
.card{background:#fff;border-radius:8px;padding:12px;box-shadow:0 1px 3px rgba(0,0,0,.15)}
h2{font-size:14px;margin:0 0 8px 0;color:#555}
#scene{width:396px;height:330px;perspective:700px;overflow:hidden;position:relative}
#camera{position:absolute;left:198px;top:175px;transform-style:preserve-3d;transform:rotateX(55deg)}
.ground{position:absolute;left:-150px;top:-150px;width:300px;height:300px;border-radius:50%;
 background:radial-gradient(#e8eef5,#c9d6e3);transform:translateZ(-60px)}
.nlabel{position:absolute;font-weight:700;color:#0d47a1;transform:translateZ(-58px)}
#body{position:absolute;transform-style:preserve-3d}
.face{position:absolute;border:1px solid #333;opacity:.82;display:flex;align-items:center;
 justify-content:center;font-size:11px;color:#111}
.axis{position:absolute;height:4px;transform-origin:0 50%;border-radius:2px}
.axis span{position:absolute;right:-14px;top:-8px;font-weight:700;font-size:13px}
#values td{padding:2px 8px;font-variant-numeric:tabular-nums} #values td:first-child{color:#666}
#status{min-height:3em;font-size:13px}
#cal{display:none;width:420px} .bar{height:16px;margin:6px 0;background:#ddd;border-radius:6px;overflow:hidden}
.bar div{height:100%;background:#43a047;width:0}
</style></head><body>
<header><span>Azimuth live: <b id="source">connecting</b></span>
<span id="conn" class="ok">connected</span>
<span>rate <b id="rate">-</b> Hz</span><span>latency p50 <b id="lat50">-</b> ms, p99 <b id="lat99">-</b> ms</span>
<span>rows <b id="rows">0</b></span><span>malformed <b id="malformed">0</b></span><span>lost <b id="lost">0</b></span></header>
<main>
<div class="card orient"><h2>Body axes (x red, y green, z blue) in the north-east-down frame, seen from above the south</h2>
<div id="scene"><div id="camera"><div class="ground"></div>
<div class="nlabel" style="left:-6px;top:-150px">N</div><div class="nlabel" style="left:155px;top:-10px">E</div>
<div id="body">
 <div class="face" style="width:140px;height:100px;left:-70px;top:-50px;background:#90caf9;transform:translateZ(10px)">top (-z)</div>
 <div class="face" style="width:140px;height:100px;left:-70px;top:-50px;background:#546e7a;transform:translateZ(-10px)"></div>
 <div class="face" style="width:140px;height:20px;left:-70px;top:-10px;background:#64b5f6;transform:translateY(-50px) rotateX(90deg)">front (+x)</div>
 <div class="face" style="width:140px;height:20px;left:-70px;top:-10px;background:#78909c;transform:translateY(50px) rotateX(90deg)"></div>
 <div class="face" style="width:20px;height:100px;left:-10px;top:-50px;background:#81c784;transform:translateX(70px) rotateY(90deg)"></div>
 <div class="face" style="width:20px;height:100px;left:-10px;top:-50px;background:#a5d6a7;transform:translateX(-70px) rotateY(90deg)"></div>
 <div class="axis" style="width:110px;background:#e53935;transform:rotateZ(-90deg)"><span style="color:#e53935">x</span></div>
 <div class="axis" style="width:110px;background:#43a047"><span style="color:#43a047">y</span></div>
 <div class="axis" style="width:90px;background:#1e88e5;transform:rotateY(90deg)"><span style="color:#1e88e5">z</span></div>
</div></div></div></div>
<div class="card orient"><h2>Heading (compass rose)</h2>
<svg id="compass" width="216" height="216" viewBox="-108 -108 216 216">
 <circle r="100" fill="#fff" stroke="#333" stroke-width="2"/>
 <g id="rose"></g>
 <path d="M0,-104 L-7,-88 L7,-88 Z" fill="#e53935"/>
 <text id="headingText" y="6" text-anchor="middle" font-size="22" font-weight="700">-</text>
</svg>
<table id="values">
<tr><td>t</td><td><span id="t">-</span> s</td></tr>
<tr><td>heading</td><td><span id="heading">-</span> deg</td></tr>
<tr><td>true heading</td><td><span id="headingTrue">-</span></td></tr>
<tr><td>yaw</td><td><span id="yaw">-</span> deg</td></tr>
<tr><td>pitch</td><td><span id="pitch">-</span> deg</td></tr>
<tr><td>roll</td><td><span id="roll">-</span> deg</td></tr>
</table></div>
<div class="card orient"><h2>Attitude (pitch and roll)</h2>
<svg width="216" height="216" viewBox="-108 -108 216 216">
 <defs><clipPath id="clip"><circle r="100"/></clipPath></defs>
 <g clip-path="url(#clip)"><g id="horizon">
  <rect x="-300" y="-600" width="600" height="600" fill="#64b5f6"/>
  <rect x="-300" y="0" width="600" height="600" fill="#a1887f"/>
  <line x1="-300" y1="0" x2="300" y2="0" stroke="#fff" stroke-width="2"/>
  <g id="ladder" stroke="#fff" stroke-width="1.5"></g></g></g>
 <circle r="100" fill="none" stroke="#333" stroke-width="2"/>
 <path d="M-60,0 L-20,0 L-10,10 M60,0 L20,0 L10,10" stroke="#ffeb3b" stroke-width="4" fill="none"/>
 <circle r="3" fill="#ffeb3b"/>
</svg>
<h2>Gyro bias [deg/s]</h2><div id="bias">-</div>
<h2>Status</h2><div id="status">-</div>
</div>
<div class="card" id="cal"><h2>Magnetometer calibration (calibrate mag --live)</h2>
<div>direction coverage <b id="coverage">0</b> (fraction of 26 direction bins visited)</div>
<div class="bar"><div id="coverageBar"></div></div>
<div>corrected |h| spread <b id="spread">-</b> (std / mean), residual <b id="residual">-</b> LSB</div>
<div>samples <b id="samples">0</b></div><p id="calState"></p></div></main>
<script>
(function(){
  var $=function(id){return document.getElementById(id);};
  var rose=$('rose'), ns='http://www.w3.org/2000/svg';
  for(var a=0;a<360;a+=10){var l=document.createElementNS(ns,'line');var r0=a%30?92:86;
    var s=Math.sin(a*Math.PI/180),c=Math.cos(a*Math.PI/180);
    l.setAttribute('x1',r0*s);l.setAttribute('y1',-r0*c);l.setAttribute('x2',100*s);l.setAttribute('y2',-100*c);
    l.setAttribute('stroke','#333');rose.appendChild(l);
    if(a%90===0){var t=document.createElementNS(ns,'text');t.textContent='NESW'[a/90];
      t.setAttribute('x',72*s);t.setAttribute('y',-72*c+6);t.setAttribute('text-anchor','middle');
      t.setAttribute('font-weight','700');t.setAttribute('fill',a?'#333':'#e53935');rose.appendChild(t);}}
  var ladder=$('ladder');
  for(var p=-60;p<=60;p+=10){if(!p)continue;var ln=document.createElementNS(ns,'line');
    ln.setAttribute('x1',-20);ln.setAttribute('x2',20);ln.setAttribute('y1',-p*2);ln.setAttribute('y2',-p*2);ladder.appendChild(ln);}
  function f(v,d){return v===null||v===undefined||isNaN(v)?'-':Number(v).toFixed(d);}
  function show(s){
    $('source').textContent=s.source; $('conn').textContent=s.connected?'connected':'disconnected: waiting for the device';
    $('conn').className=s.connected?'ok':'bad';
    $('rate').textContent=f(s.rate_hz,1); $('lat50').textContent=f(s.latency_p50_ms,2); $('lat99').textContent=f(s.latency_p99_ms,2);
    $('rows').textContent=s.rows; $('malformed').textContent=s.malformed; $('lost').textContent=s.lost;
    $('t').textContent=f(s.t,3); $('heading').textContent=f(s.heading,1); $('headingText').textContent=f(s.heading,0)+'\u00b0';
    $('headingTrue').textContent=s.heading_true===null?'(give --declination or --lat/--lon)':f(s.heading_true,1)+' deg';
    $('yaw').textContent=f(s.yaw,1); $('pitch').textContent=f(s.pitch,1); $('roll').textContent=f(s.roll,1);
    $('bias').textContent=s.bias.map(function(b){return f(b,3);}).join(', ');
    $('status').textContent=s.status_words||'-';
    rose.setAttribute('transform','rotate('+(-(s.heading||0))+')');
    $('horizon').setAttribute('transform','rotate('+(-(s.roll||0))+') translate(0,'+(2*(s.pitch||0))+')');
    // R(q_nb) maps body to NED; the view maps NED to screen (x east, y south, z up) by P, and the
    // body geometry is drawn at P e_i, so the element's matrix is P R P^T.
    var w=s.q[0],x=s.q[1],y=s.q[2],z=s.q[3];
    if(w!==null){
      var R=[[1-2*(y*y+z*z),2*(x*y-w*z),2*(x*z+w*y)],[2*(x*y+w*z),1-2*(x*x+z*z),2*(y*z-w*x)],[2*(x*z-w*y),2*(y*z+w*x),1-2*(x*x+y*y)]];
      var P=[[0,1,0],[-1,0,0],[0,0,-1]],M=[[0,0,0],[0,0,0],[0,0,0]];
      for(var i=0;i<3;i++)for(var j=0;j<3;j++){var acc=0;for(var k=0;k<3;k++)for(var m=0;m<3;m++)acc+=P[i][k]*R[k][m]*P[j][m];M[i][j]=acc;}
      $('body').style.transform='matrix3d('+[M[0][0],M[1][0],M[2][0],0,M[0][1],M[1][1],M[2][1],0,M[0][2],M[1][2],M[2][2],0,0,0,0,1].join(',')+')';
    }
    if(s.calibrating){$('cal').style.display='block';
      [].forEach.call(document.querySelectorAll('.orient'),function(c){c.style.display='none';});$('coverage').textContent=f(s.coverage,2);
      $('coverageBar').style.width=Math.round(100*Math.min(1,s.coverage))+'%';
      $('residual').textContent=f(s.residual,4);$('spread').textContent=f(s.norm_spread,4);
      $('samples').textContent=s.samples;$('calState').textContent=s.calibration_state;}
  }
  // The state when the page was served (so that it shows data at once), then every update.
  var initial=/*INITIAL_STATE*/null;
  if(initial&&initial.q)show(initial);
  var es=new EventSource('/events');
  es.onmessage=function(e){show(JSON.parse(e.data));};
  es.onerror=function(){$('conn').textContent='page disconnected from azimuth';$('conn').className='bad';};
})();
</script></body></html>
)HTML";
  return kPage;
}

}  // namespace azimuth::live
