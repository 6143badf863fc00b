apiVersion: v1
kind: Service
metadata:
  name: caplan
  labels:
    app.kubernetes.io/name: caplan
spec:
  type: ClusterIP  # put an Ingress or a LoadBalancer Service in front for outside clients
  selector:
    app.kubernetes.io/name: caplan
  ports:
    - name: http
      port: 80
      targetPort: http
