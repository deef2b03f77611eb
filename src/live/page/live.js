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
    $('tiltSigma').textContent=f(s.tilt_sigma_deg,2); $('headingSigma').textContent=f(s.heading_sigma_deg,2);
    $('magDisturbed').textContent=s.mag_disturbed?'disturbed':'clean';
    $('accDisturbed').textContent=s.acc_disturbed?'rejected':'fused';
    $('linAccN').textContent=s.lin_acc_n.map(function(v){return f(v,2);}).join(', ');
    $('hardIron').textContent=s.hard_iron.map(function(v){return f(v,2);}).join(', ');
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
      $('coverageNeed').style.left=Math.round(100*Math.min(1,s.min_coverage))+'%';
      $('coverageNeedText').textContent=f(s.min_coverage,2);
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
