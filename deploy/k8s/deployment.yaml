# caplan planning service: stateless pods, so any number of replicas can sit behind the Service.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: caplan
  labels:
    app.kubernetes.io/name: caplan
spec:
  replicas: 2
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: caplan
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: caplan
    spec:
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: caplan
          image: caplan:0.1.0  # build with: docker build -t caplan:0.1.0 .  (then push to your registry)
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8000
          env:
            # One worker process per pod: scale with replicas, not workers, so the HPA sees load.
            - name: CAPLAN_WORKERS
              value: "1"
            - name: CAPLAN_PLAN_CONCURRENCY
              value: "2"
            - name: CAPLAN_PLAN_TIMEOUT_S
              value: "10"
            - name: CAPLAN_MAX_CELLS
              value: "4000000"
            - name: CAPLAN_MAX_BODY_BYTES
              value: "8388608"
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi  # the largest allowed request (4 M cells) fits with room to spare
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: numba-cache  # the only path the service writes
              mountPath: /var/cache/caplan
          startupProbe:  # the first start may compile the kernels
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 60
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
      volumes:
        - name: numba-cache
          emptyDir:
            medium: Memory
            sizeLimit: 256Mi
      terminationGracePeriodSeconds: 20  # a request's deadline (10 s) plus margin
